#pragma once
// SHA-256 (FIPS 180-4), for the provenance of the files a run depends on (an FMU): a content hash a
// user can check with sha256sum.
#include <array>
#include <cstdint>
#include <string>

namespace ftcmc::io {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t n);
  /// The digest; the object is spent afterwards.
  std::array<std::uint8_t, 32> finish();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buf_{};
  std::size_t used_ = 0;
  std::uint64_t bytes_ = 0;
};

/// Lower-case hex of the digest of a text.
std::string sha256_hex(const std::string& data);
/// Lower-case hex of the digest of a file's bytes; throws IoError if it cannot be read.
std::string sha256_file_hex(const std::string& path);

}  // namespace ftcmc::io
