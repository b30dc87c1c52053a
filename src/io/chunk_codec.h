#pragma once
// The encoding of an HDF5 chunk under the shuffle + deflate filters (the pipeline every ftcmc table
// uses), done outside HDF5: workers encode their run's history rows in parallel, and the assembly
// writes the encoded chunks as they are (H5Dwrite_chunk) instead of compressing them one by one.
// The one place that sees zlib.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace ftcmc::io {

class ChunkEncoder {
 public:
  /// deflate level 0..9; 0 encodes with the shuffle filter alone (the pipeline then has no deflate).
  explicit ChunkEncoder(int level);
  ~ChunkEncoder();
  ChunkEncoder(const ChunkEncoder&) = delete;
  ChunkEncoder& operator=(const ChunkEncoder&) = delete;
  /// n float32 values: shuffled (byte planes, as HDF5's H5Z_FILTER_SHUFFLE with element size 4),
  /// then deflated (zlib stream, as H5Z_FILTER_DEFLATE). One zlib state, reset per chunk.
  void encode(const float* values, std::size_t n, std::vector<char>& out);
  int level() const { return level_; }

 private:
  int level_;
  struct State;
  std::unique_ptr<State> z_;
  std::vector<unsigned char> shuffled_;
};

/// The inverse, for tests and for reading a chunk back without HDF5: false if the bytes are not an
/// encoding of n values at this level.
bool decode_chunk(const char* data, std::size_t size, int level, std::size_t n, float* out);

}  // namespace ftcmc::io
