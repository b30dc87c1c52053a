#pragma once
// The encoding of an HDF5 chunk under the filters of ftcmc's history tables, done outside HDF5:
// workers encode their run's history rows in parallel, and the assembly writes the encoded chunks as
// they are (H5Dwrite_chunk) instead of compressing them one by one. The one place that sees zlib and
// libaec.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ftcmc::io {

/// A history table's codec: 0 is HDF5's shuffle filter alone, 1..9 shuffle + deflate at that level,
/// kSzip HDF5's built-in SZIP filter (H5Z_FILTER_SZIP, libaec) with nearest-neighbour pre-processing
/// on the 32-bit words.
inline constexpr int kSzip = -1;
/// SZIP pixels per block: of 8, 16 and 32, 16 gave paper_robustness histories the smallest files
/// (ratio 2.51 against 2.48), 32 encoded them 5 % faster (bench/README.md "Output cost").
inline constexpr unsigned kSzipPixelsPerBlock = 16;

/// "szip", "deflate N" or "shuffle".
std::string codec_name(int codec);

/// The SZIP filter's four parameters for a float32 little-endian chunk whose fastest dimension holds
/// n values, as HDF5's H5Pset_szip(NN, kSzipPixelsPerBlock) and its set-local callback make them
/// (options mask, bits per pixel, pixels per block, pixels per scanline).
struct SzipParams {
  unsigned mask, bits_per_pixel, pixels_per_block, pixels_per_scanline;
};
SzipParams szip_params(std::size_t n);

/// The largest encoding of n float32 values in any codec: a reader's bound on a chunk it is handed.
std::size_t max_encoded_bytes(std::size_t n);

class ChunkEncoder {
 public:
  /// A codec as above; throws std::invalid_argument for another value.
  explicit ChunkEncoder(int codec);
  ~ChunkEncoder();
  ChunkEncoder(const ChunkEncoder&) = delete;
  ChunkEncoder& operator=(const ChunkEncoder&) = delete;
  /// n float32 values as the chunk HDF5's filters would store: shuffled (byte planes, as
  /// H5Z_FILTER_SHUFFLE with element size 4) then deflated (zlib stream, as H5Z_FILTER_DEFLATE); or
  /// SZIP's (the uncompressed size as 4 little-endian bytes, then libaec's SZIP stream, as
  /// H5Z_FILTER_SZIP). One zlib state per encoder, reset per chunk.
  void encode(const float* values, std::size_t n, std::vector<char>& out);
  int level() const { return level_; }

 private:
  int level_;
  struct State;
  std::unique_ptr<State> z_;
  std::vector<unsigned char> shuffled_;
};

/// The inverse, for tests and for reading a chunk back without HDF5: false if the bytes are not an
/// encoding of n values in this codec.
bool decode_chunk(const char* data, std::size_t size, int codec, std::size_t n, float* out);

}  // namespace ftcmc::io
