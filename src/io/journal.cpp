#include "io/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <stdexcept>

namespace ftcmc::io {

namespace {

constexpr char kMagic[8] = {'F', 'T', 'C', 'M', 'C', 'J', '0', '1'};
constexpr std::uint32_t kRecordMagic = 0x31434552;  // "REC1"

class Buf {
 public:
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    b_.insert(b_.end(), p, p + sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    b_.insert(b_.end(), s.begin(), s.end());
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
    const auto* p = reinterpret_cast<const char*>(v.data());
    b_.insert(b_.end(), p, p + v.size() * sizeof(T));
  }
  const std::vector<char>& bytes() const { return b_; }

 private:
  std::vector<char> b_;
};

class Reader {
 public:
  Reader(const char* p, std::size_t n) : p_(p), n_(n) {}
  template <class T>
  T get() {
    if (i_ + sizeof(T) > n_) throw std::runtime_error("journal record too short");
    T v;
    std::memcpy(&v, p_ + i_, sizeof(T));
    i_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    if (i_ + n > n_) throw std::runtime_error("journal record too short");
    std::string s(p_ + i_, n);
    i_ += n;
    return s;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = get<std::uint32_t>();
    if (i_ + n * sizeof(T) > n_) throw std::runtime_error("journal record too short");
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), p_ + i_, n * sizeof(T));
    i_ += n * sizeof(T);
    return v;
  }

 private:
  const char* p_;
  std::size_t n_, i_ = 0;
};

void write_all(int fd, const char* p, std::size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0) throw std::runtime_error("cannot write journal " + path + ": " + std::strerror(errno));
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

std::vector<char> header_bytes(const JournalHeader& h) {
  Buf b;
  for (char c : kMagic) b.put(c);
  b.put(h.campaign_hash);
  b.str(h.created);
  b.put(h.dims);
  b.put(h.variants);
  b.put(h.channels);
  return b.bytes();
}

}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h) {
  // FNV-1a over 8-byte words (then the tail bytes): the same avalanche per step, 8x fewer steps, so
  // checksumming the journal's histories stays cheap.
  const auto* p = static_cast<const unsigned char*>(data);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, p + i, 8);
    h = (h ^ w) * 0x100000001B3ULL;
    h ^= h >> 29;
  }
  for (; i < n; ++i) h = (h ^ p[i]) * 0x100000001B3ULL;
  return h;
}

JournalWriter::JournalWriter(const std::string& path, const JournalHeader& h, bool resume, std::uint64_t valid_end)
    : path_(path) {
  if (resume) {
    fd_ = ::open(path.c_str(), O_WRONLY);
    if (fd_ < 0) throw std::runtime_error("cannot open journal " + path + ": " + std::strerror(errno));
    if (::ftruncate(fd_, static_cast<off_t>(valid_end)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0)
      throw std::runtime_error("cannot truncate journal " + path);
  } else {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd_ < 0) throw std::runtime_error("cannot create journal " + path + ": " + std::strerror(errno));
    const auto hb = header_bytes(h);
    write_all(fd_, hb.data(), hb.size(), path_);
    sync();
  }
}

JournalWriter::~JournalWriter() {
  if (fd_ >= 0) {
    ::fsync(fd_);
    ::close(fd_);
  }
}

void JournalWriter::append(const campaign::RunRecord& r) {
  Buf p;
  p.put(r.run);
  p.put(r.variant);
  p.put(r.status);
  p.put(r.t_fail);
  p.str(r.reason);
  p.vec(r.inputs);
  for (double m : r.metrics) p.put(m);
  p.put(r.samples);
  p.vec(r.history);
  const auto& payload = p.bytes();
  Buf frame;
  frame.put(kRecordMagic);
  frame.put(static_cast<std::uint32_t>(payload.size()));
  std::vector<char> all = frame.bytes();
  all.insert(all.end(), payload.begin(), payload.end());
  const std::uint64_t sum = fnv1a64(payload.data(), payload.size());
  const auto* sp = reinterpret_cast<const char*>(&sum);
  all.insert(all.end(), sp, sp + sizeof sum);
  write_all(fd_, all.data(), all.size(), path_);  // one write: the kernel has it even if we die next
}

void JournalWriter::sync() { ::fdatasync(fd_); }

JournalScan scan_journal(const std::string& path) {
  // Streams through the file: memory is one record, whatever the journal's size.
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open journal " + path);
  JournalScan s;
  std::vector<char> head(4096);
  f.read(head.data(), static_cast<std::streamsize>(head.size()));
  const std::size_t got = static_cast<std::size_t>(f.gcount());
  if (got < 8 || std::memcmp(head.data(), kMagic, 8) != 0) throw std::runtime_error(path + " is not an ftcmc journal");
  Reader hr(head.data() + 8, got - 8);
  s.header.campaign_hash = hr.get<std::uint64_t>();
  s.header.created = hr.str();
  s.header.dims = hr.get<std::uint32_t>();
  s.header.variants = hr.get<std::uint32_t>();
  s.header.channels = hr.get<std::uint32_t>();
  std::uint64_t pos = header_bytes(s.header).size();
  s.valid_end = pos;
  f.clear();
  std::vector<char> buf;
  for (;;) {
    f.seekg(static_cast<std::streamoff>(pos));
    char frame[8];
    if (!f.read(frame, 8)) break;
    std::uint32_t magic, len;
    std::memcpy(&magic, frame, 4);
    std::memcpy(&len, frame + 4, 4);
    if (magic != kRecordMagic || len > (1u << 30)) break;
    buf.resize(len + 8);
    if (!f.read(buf.data(), static_cast<std::streamsize>(buf.size()))) break;
    std::uint64_t sum;
    std::memcpy(&sum, buf.data() + len, 8);
    if (sum != fnv1a64(buf.data(), len) || len < 8) break;
    JournalEntry e;
    std::memcpy(&e.run, buf.data(), 4);
    std::memcpy(&e.variant, buf.data() + 4, 4);
    e.offset = pos + 8;
    e.length = len;
    s.entries.push_back(e);
    pos += 8 + len + 8;
    s.valid_end = pos;
  }
  return s;
}

campaign::RunRecord read_record(std::ifstream& f, const JournalEntry& e) {
  f.clear();
  f.seekg(static_cast<std::streamoff>(e.offset));
  std::vector<char> buf(e.length);
  f.read(buf.data(), e.length);
  if (!f) throw std::runtime_error("cannot read a journal record");
  Reader r(buf.data(), buf.size());
  campaign::RunRecord rec;
  rec.run = r.get<std::uint32_t>();
  rec.variant = r.get<std::uint32_t>();
  rec.status = r.get<std::int32_t>();
  rec.t_fail = r.get<double>();
  rec.reason = r.str();
  rec.inputs = r.vec<double>();
  for (double& m : rec.metrics) m = r.get<double>();
  rec.samples = r.get<std::uint32_t>();
  rec.history = r.vec<float>();
  return rec;
}

}  // namespace ftcmc::io
