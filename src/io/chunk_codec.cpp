#include "io/chunk_codec.h"

#include <zlib.h>
extern "C" {
#include <szlib.h>
}

#include <algorithm>
#include <bit>
#include <cstring>
#include <stdexcept>

namespace ftcmc::io {

// The chunks are the file's bytes as they are in memory: float32 little-endian.
static_assert(std::endian::native == std::endian::little, "history chunks are encoded from little-endian floats");

std::string codec_name(int codec) {
  if (codec == kSzip) return "szip";
  if (codec == 0) return "shuffle";
  return "deflate " + std::to_string(codec);
}

SzipParams szip_params(std::size_t n) {
  // H5Pset_szip always sets K13 and raw (no SZIP header), clears CHIP; set-local adds the byte order
  // and derives the scanline from the chunk's fastest dimension (HDF5 1.10, H5Pocpl.c, H5Zszip.c).
  SzipParams p{};
  p.mask = SZ_NN_OPTION_MASK | SZ_ALLOW_K13_OPTION_MASK | SZ_RAW_OPTION_MASK | SZ_LSB_OPTION_MASK;
  p.bits_per_pixel = 32;
  p.pixels_per_block = kSzipPixelsPerBlock;
  const std::size_t most = static_cast<std::size_t>(kSzipPixelsPerBlock) * SZ_MAX_BLOCKS_PER_SCANLINE;
  p.pixels_per_scanline = static_cast<unsigned>(n < kSzipPixelsPerBlock ? n : std::min(most, n));
  return p;
}

std::size_t max_encoded_bytes(std::size_t n) {
  // Above deflateBound and above SZIP's worst case: libaec codes a 32-bit pixel as four 8-bit
  // samples, and a block sent uncompressed costs its identifier, 131 bits per 128 (+2.3 %); plus the
  // SZIP size word.
  return 4 * n + 4 * n / 16 + 1024;
}

struct ChunkEncoder::State {
  z_stream z{};
  bool ready = false;
};

ChunkEncoder::ChunkEncoder(int codec) : level_(codec), z_(std::make_unique<State>()) {
  if (level_ != kSzip && (level_ < 0 || level_ > 9)) throw std::invalid_argument("history codec must be szip or a deflate level 0..9");
  if (level_ > 0) {
    if (deflateInit(&z_->z, level_) != Z_OK) throw std::runtime_error("zlib: deflateInit failed");
    z_->ready = true;
  }
}

ChunkEncoder::~ChunkEncoder() {
  if (z_->ready) deflateEnd(&z_->z);
}

namespace {
void shuffle4(const float* v, std::size_t n, unsigned char* out) {
  const auto* b = reinterpret_cast<const unsigned char*>(v);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < 4; ++j) out[j * n + i] = b[4 * i + j];
}

SZ_com_t szip_com(std::size_t n) {
  const SzipParams p = szip_params(n);
  SZ_com_t c{};
  c.options_mask = static_cast<int>(p.mask);
  c.bits_per_pixel = static_cast<int>(p.bits_per_pixel);
  c.pixels_per_block = static_cast<int>(p.pixels_per_block);
  c.pixels_per_scanline = static_cast<int>(p.pixels_per_scanline);
  return c;
}
}  // namespace

void ChunkEncoder::encode(const float* values, std::size_t n, std::vector<char>& out) {
  const std::size_t bytes = 4 * n;
  if (level_ == kSzip) {
    // HDF5's own filter refuses a chunk SZIP would grow (and stores it unfiltered); its decoder takes
    // any length, so the rare grown chunk is kept as SZIP here and every chunk has one form.
    if (n < kSzipPixelsPerBlock) throw std::invalid_argument("szip: a chunk holds fewer values than a block");
    out.resize(max_encoded_bytes(n));
    const auto size = static_cast<std::uint32_t>(bytes);
    for (int i = 0; i < 4; ++i) out[static_cast<std::size_t>(i)] = static_cast<char>((size >> (8 * i)) & 0xffu);
    SZ_com_t c = szip_com(n);
    std::size_t len = out.size() - 4;
    if (SZ_BufftoBuffCompress(out.data() + 4, &len, values, bytes, &c) != SZ_OK) throw std::runtime_error("szip: a chunk did not encode");
    out.resize(4 + len);
    return;
  }
  if (level_ == 0) {
    out.resize(bytes);
    shuffle4(values, n, reinterpret_cast<unsigned char*>(out.data()));
    return;
  }
  shuffled_.resize(bytes);
  shuffle4(values, n, shuffled_.data());
  z_stream& z = z_->z;
  deflateReset(&z);
  out.resize(deflateBound(&z, bytes));
  z.next_in = shuffled_.data();
  z.avail_in = static_cast<uInt>(bytes);
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  if (deflate(&z, Z_FINISH) != Z_STREAM_END) throw std::runtime_error("zlib: deflate did not finish a chunk");
  out.resize(z.total_out);
}

bool decode_chunk(const char* data, std::size_t size, int codec, std::size_t n, float* out) {
  if (codec == kSzip) {
    if (size < 4 || n < kSzipPixelsPerBlock) return false;
    std::uint32_t stored = 0;
    for (int i = 0; i < 4; ++i) stored |= static_cast<std::uint32_t>(static_cast<unsigned char>(data[i])) << (8 * i);
    if (stored != 4 * n) return false;
    SZ_com_t c = szip_com(n);
    std::size_t len = 4 * n;
    return SZ_BufftoBuffDecompress(out, &len, data + 4, size - 4, &c) == SZ_OK && len == 4 * n;
  }
  std::vector<unsigned char> plain(4 * n);
  if (codec == 0) {
    if (size != plain.size()) return false;
    std::memcpy(plain.data(), data, size);
  } else {
    uLongf len = static_cast<uLongf>(plain.size());
    if (uncompress(plain.data(), &len, reinterpret_cast<const Bytef*>(data), static_cast<uLong>(size)) != Z_OK || len != plain.size())
      return false;
  }
  auto* b = reinterpret_cast<unsigned char*>(out);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < 4; ++j) b[4 * i + j] = plain[j * n + i];
  return true;
}

}  // namespace ftcmc::io
