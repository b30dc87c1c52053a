#include "io/chunk_codec.h"

#include <zlib.h>

#include <cstring>
#include <stdexcept>

namespace ftcmc::io {

struct ChunkEncoder::State {
  z_stream z{};
  bool ready = false;
};

ChunkEncoder::ChunkEncoder(int level) : level_(level), z_(std::make_unique<State>()) {
  if (level_ < 0 || level_ > 9) throw std::invalid_argument("deflate level must be 0..9");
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
}  // namespace

void ChunkEncoder::encode(const float* values, std::size_t n, std::vector<char>& out) {
  const std::size_t bytes = 4 * n;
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

bool decode_chunk(const char* data, std::size_t size, int level, std::size_t n, float* out) {
  std::vector<unsigned char> plain(4 * n);
  if (level == 0) {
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
