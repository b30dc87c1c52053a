#include "store/journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "io/chunk_codec.h"
#include "util/error.h"

namespace ftcmc::campaign {


namespace {

constexpr char kMagic[8] = {'F', 'T', 'C', 'M', 'C', 'J', '0', '3'};
constexpr char kOldMagicPrefix[7] = {'F', 'T', 'C', 'M', 'C', 'J', '0'};
constexpr std::uint32_t kRecordMagic = 0x33434552;  // "REC3"
constexpr std::uint32_t kMaxPayload = 1u << 30;      // a record's history is bounded far below this
constexpr std::uint32_t kMaxReason = 4096;
constexpr std::size_t kFrame = 8, kSum = 8;          // magic + length, checksum

class Buf {
 public:
  explicit Buf(std::vector<char>& b) : b_(b) { b_.clear(); }
  template <class T>
  void put(const T& v) {
    bytes(&v, sizeof(T));
  }
  void str(const std::string& s) {
    put<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    bytes(s.data(), s.size());
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    put<std::uint32_t>(static_cast<std::uint32_t>(v.size()));
    bytes(v.data(), v.size() * sizeof(T));
  }
  // GCC 12 at -O3 reports a false -Wstringop-overflow on this copy into a grown vector (its
  // range analysis loses the size after resize; GCC bug 106199 and relatives).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-overflow"
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
  void bytes(const void* p, std::size_t n) {
    if (n == 0) return;
    const std::size_t at = b_.size();
    b_.resize(at + n);
    std::memcpy(b_.data() + at, p, n);
  }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

 private:
  std::vector<char>& b_;
};

// Bounds-checked decoding: any length field that points past the payload makes the record invalid.
class Reader {
 public:
  Reader(const char* p, std::size_t n) : p_(p), n_(n) {}
  bool ok() const { return ok_; }
  bool at_end() const { return i_ == n_; }
  template <class T>
  T get() {
    T v{};
    if (!ok_ || n_ - i_ < sizeof(T)) return ok_ = false, v;
    std::memcpy(&v, p_ + i_, sizeof(T));
    i_ += sizeof(T);
    return v;
  }
  void str(std::string& s, std::size_t max) {
    const auto n = get<std::uint32_t>();
    if (!ok_ || n > max || n_ - i_ < n) return void(ok_ = false);
    s.assign(p_ + i_, n);
    i_ += n;
  }
  template <class T>
  void vec(std::vector<T>& v) {
    const auto n = get<std::uint32_t>();
    if (!ok_ || (n_ - i_) / sizeof(T) < n) return void(ok_ = false);
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), p_ + i_, n * sizeof(T));
    i_ += n * sizeof(T);
  }

 private:
  const char* p_;
  std::size_t n_, i_ = 0;
  bool ok_ = true;
};

std::string errno_text() { return std::strerror(errno); }

void write_all(int fd, const char* p, std::size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) throw IoError("cannot write the journal " + path + ": " + (w < 0 ? errno_text() : "no progress"));
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

bool read_at(int fd, std::uint64_t off, char* p, std::size_t n) {
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, static_cast<off_t>(off));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
    off += static_cast<std::uint64_t>(r);
  }
  return true;
}

void header_payload(const JournalHeader& h, std::vector<char>& out) {
  Buf b(out);
  b.put(h.campaign_hash);
  b.put(h.schema_hash);
  b.str(h.created);
  b.put(h.dims);
  b.put(h.variants);
  b.put(h.channels);
  b.put(h.run_begin);
  b.put(h.run_end);
  b.put(h.history_width);
  b.put(h.history_level);
  b.put(h.extra);
}

// Decodes and validates a record payload against the header: every field in range, and exactly the
// payload's bytes used. False for anything else.
// A history's buffers, kept aside when a record into the same slot has none and handed to the next
// that has one: reading millions of records then neither allocates nor faults their pages in again
// (malloc and page faults were half of an assembly's reading, perf). There are never more than the
// histories held at once.
using SpareChunks = std::vector<std::vector<std::vector<char>>>;

bool decode(const char* p, std::size_t n, const JournalHeader& h, campaign::RunRecord& r, SpareChunks& spare) {
  Reader in(p, n);
  r.run = in.get<std::uint32_t>();
  r.variant = in.get<std::uint32_t>();
  r.status = in.get<std::int32_t>();
  r.t_fail = in.get<double>();
  in.str(r.reason, kMaxReason);
  in.vec(r.inputs);
  in.vec(r.extra);
  for (double& m : r.metrics) m = in.get<double>();
  r.samples = in.get<std::uint32_t>();
  const auto nchunks = in.get<std::uint32_t>();
  if (!in.ok() || (nchunks != 0 && nchunks != h.channels)) return false;
  if (nchunks == 0 && !r.chunks.empty()) {
    spare.push_back(std::move(r.chunks));
    r.chunks.clear();
  }
  if (nchunks > 0 && r.chunks.empty() && !spare.empty()) {
    r.chunks = std::move(spare.back());
    spare.pop_back();
  }
  r.chunks.resize(nchunks);
  const std::size_t max_chunk = io::max_encoded_bytes(h.history_width);
  for (auto& c : r.chunks) {
    in.vec(c);
    if (c.empty() || c.size() > max_chunk) return false;
  }
  return in.ok() && in.at_end() && r.run >= h.run_begin && r.run < h.run_end && r.variant < h.variants && r.status >= 0 &&
         r.status < sim::kRunStatusCount && r.inputs.size() == h.dims && r.extra.size() == h.extra && r.samples <= h.history_width &&
         (r.samples > 0) == (nchunks > 0);
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

JournalScan scan_journal(const std::string& path) {
  std::vector<JournalEntry> entries;
  JournalScan s = scan_journal(path, [&](const JournalEntry& e) { entries.push_back(e); });
  s.entries = std::move(entries);
  return s;
}

namespace {
JournalScan scan_impl(const std::string& path, const FunctionRef<void(const JournalEntry&)>* visit, bool header_only) {
  const Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) throw IoError("cannot open the journal " + path + ": " + errno_text());
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode)) throw InputError(path, 0, "", "the journal is not a regular file");
  const std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
  JournalScan s;

  // Header: magic, length, payload, checksum. Shorter than that (a kill before it was complete, or
  // a disk full at start): the journal holds nothing.
  char head[12];
  if (size < sizeof head || !read_at(fd.get(), 0, head, sizeof head)) return s.empty = true, s;
  if (std::memcmp(head, kMagic, 8) != 0) {
    if (std::memcmp(head, kOldMagicPrefix, 7) == 0)
      throw InputError(path, 0, "", "a journal of an older ftcmc format: resume it with that build, or start again with --force");
    throw InputError(path, 0, "", "not an ftcmc journal");
  }
  std::uint32_t hlen;
  std::memcpy(&hlen, head + 8, 4);
  if (hlen > 4096) throw InputError(path, 0, "", "damaged journal header (length " + std::to_string(hlen) + ")");
  if (size < 12 + hlen + kSum) return s.empty = true, s;
  std::vector<char> buf(hlen + kSum);
  if (!read_at(fd.get(), 12, buf.data(), buf.size())) return s.empty = true, s;
  std::uint64_t sum;
  std::memcpy(&sum, buf.data() + hlen, 8);
  if (sum != fnv1a64(buf.data(), hlen))
    throw InputError(path, 0, "", "damaged journal header (checksum): its campaign cannot be told; start again with --force");
  {
    Reader hr(buf.data(), hlen);
    s.header.campaign_hash = hr.get<std::uint64_t>();
    s.header.schema_hash = hr.get<std::uint64_t>();
    hr.str(s.header.created, 64);
    s.header.dims = hr.get<std::uint32_t>();
    s.header.variants = hr.get<std::uint32_t>();
    s.header.channels = hr.get<std::uint32_t>();
    s.header.run_begin = hr.get<std::uint64_t>();
    s.header.run_end = hr.get<std::uint64_t>();
    s.header.history_width = hr.get<std::uint32_t>();
    s.header.history_level = hr.get<std::int32_t>();
    s.header.extra = hr.get<std::uint32_t>();
    if (!hr.ok() || !hr.at_end()) throw InputError(path, 0, "", "damaged journal header (layout)");
  }
  const std::uint64_t first = 12 + hlen + kSum;
  s.first = first;
  s.valid_end = first;
  if (header_only) return s;

  // An intact record at pos: its frame, a plausible length, the checksum and a valid payload.
  campaign::RunRecord rec;
  SpareChunks spare;
  std::uint32_t len = 0;
  auto intact = [&](std::uint64_t pos) {
    char frame[kFrame];
    if (size - pos < kFrame + kSum || !read_at(fd.get(), pos, frame, kFrame)) return false;
    std::uint32_t magic;
    std::memcpy(&magic, frame, 4);
    std::memcpy(&len, frame + 4, 4);
    if (magic != kRecordMagic || len > kMaxPayload || size - pos - kFrame - kSum < len) return false;
    buf.resize(len + kSum);
    if (!read_at(fd.get(), pos + kFrame, buf.data(), buf.size())) return false;
    std::memcpy(&sum, buf.data() + len, 8);
    return sum == fnv1a64(buf.data(), len) && decode(buf.data(), len, s.header, rec, spare);
  };
  // The next position after from where an intact record starts (size if none): a search for the
  // frame's magic word, 1 MiB at a time.
  auto resync = [&](std::uint64_t from) {
    std::vector<char> win(1 << 20);
    char m[4];
    std::memcpy(m, &kRecordMagic, 4);
    for (std::uint64_t at = from; at + 4 <= size; at += win.size() - 3) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(win.size(), size - at));
      if (!read_at(fd.get(), at, win.data(), n)) break;
      for (const char* p = win.data(); (p = static_cast<const char*>(::memmem(p, n - static_cast<std::size_t>(p - win.data()), m, 4)));
           ++p) {
        const std::uint64_t cand = at + static_cast<std::uint64_t>(p - win.data());
        if (intact(cand)) return cand;
      }
      if (n < win.size()) break;
    }
    return size;
  };

  std::uint64_t pos = first;
  while (pos < size) {
    if (intact(pos)) {
      (*visit)(JournalEntry{rec.run, rec.variant, pos + kFrame, len, rec.samples});
      ++s.records;
      pos += kFrame + len + kSum;
      s.valid_end = pos;
      continue;
    }
    const std::uint64_t next = resync(pos + 1);
    if (next >= size) {
      s.torn_tail = size - pos;
      break;
    }
    s.damaged.push_back({pos, next});
    pos = next;
  }
  return s;
}

}  // namespace

JournalScan scan_journal_header(const std::string& path) { return scan_impl(path, nullptr, true); }

JournalScan scan_journal(const std::string& path, FunctionRef<void(const JournalEntry&)> visit) {
  return scan_impl(path, &visit, false);
}

JournalWalk::JournalWalk(const std::string& path, const JournalScan& scan) : path_(path), scan_(scan) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw IoError("cannot open the journal " + path + ": " + errno_text());
  rewind();
}

JournalWalk::~JournalWalk() {
  if (fd_ >= 0) ::close(fd_);
}

void JournalWalk::rewind() {
  pos_ = scan_.first;
  damage_ = 0;
}

bool JournalWalk::next(JournalEntry& e) {
  // The scan's own walk: record after record, jumping over each damaged range it found.
  while (damage_ < scan_.damaged.size() && pos_ >= scan_.damaged[damage_].begin) {
    if (pos_ == scan_.damaged[damage_].begin) pos_ = scan_.damaged[damage_].end;
    ++damage_;
  }
  if (pos_ >= scan_.valid_end) return false;
  char head[kFrame + 8];
  if (!read_at(fd_, pos_, head, sizeof head)) throw InputError(path_, 0, "", "the journal changed since it was scanned");
  std::uint32_t len;
  std::memcpy(&len, head + 4, 4);
  std::memcpy(&e.run, head + kFrame, 4);
  std::memcpy(&e.variant, head + kFrame + 4, 4);
  e.offset = pos_ + kFrame;
  e.length = len;
  e.samples = 0;
  pos_ += kFrame + len + kSum;
  return true;
}

JournalWriter::JournalWriter(const std::string& path, const JournalHeader& h, bool resume, std::uint64_t valid_end)
    : path_(path) {
  if (resume) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd_ < 0) throw IoError("cannot open the journal " + path + ": " + errno_text());
    if (::ftruncate(fd_, static_cast<off_t>(valid_end)) != 0 || ::lseek(fd_, 0, SEEK_END) < 0)
      throw IoError("cannot truncate the journal " + path + ": " + errno_text());
    return;
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IoError("cannot create the journal " + path + ": " + errno_text());
  std::vector<char> payload, all;
  header_payload(h, payload);
  Buf frame(all);
  frame.bytes(kMagic, 8);
  frame.put(static_cast<std::uint32_t>(payload.size()));
  frame.bytes(payload.data(), payload.size());
  frame.put(fnv1a64(payload.data(), payload.size()));
  write_all(fd_, all.data(), all.size(), path_);
  sync();
}

JournalWriter::~JournalWriter() {
  if (fd_ >= 0) {
    ::fsync(fd_);
    ::close(fd_);
  }
}

void JournalWriter::append(const campaign::RunRecord& r) {
  // Frame and payload in one buffer, so that one write(2) hands the whole record to the kernel.
  Buf p(buf_);
  p.put(kRecordMagic);
  p.put(std::uint32_t{0});  // length, filled below
  p.put(r.run);
  p.put(r.variant);
  p.put(r.status);
  p.put(r.t_fail);
  p.str(r.reason.size() > kMaxReason ? r.reason.substr(0, kMaxReason) : r.reason);
  p.vec(r.inputs);
  p.vec(r.extra);
  for (double m : r.metrics) p.put(m);
  p.put(r.samples);
  p.put(static_cast<std::uint32_t>(r.chunks.size()));
  for (const auto& c : r.chunks) p.vec(c);
  const auto len = static_cast<std::uint32_t>(buf_.size() - kFrame);
  std::memcpy(buf_.data() + 4, &len, 4);
  p.put(fnv1a64(buf_.data() + kFrame, len));
  write_all(fd_, buf_.data(), buf_.size(), path_);
}

void JournalWriter::sync() {
  if (::fdatasync(fd_) != 0) throw IoError("cannot flush the journal " + path_ + ": " + errno_text());
}

JournalReader::JournalReader(const std::string& path, const JournalHeader& h) : path_(path), header_(h) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw IoError("cannot open the journal " + path + ": " + errno_text());
}

JournalReader::~JournalReader() {
  if (fd_ >= 0) ::close(fd_);
}

campaign::RunRecord JournalReader::read(const JournalEntry& e) {
  campaign::RunRecord r;
  read(e, r);
  return r;
}

void JournalReader::read(const JournalEntry& e, campaign::RunRecord& r) {
  buf_.resize(e.length + kSum);
  std::uint64_t sum = 0;
  if (read_at(fd_, e.offset, buf_.data(), buf_.size())) std::memcpy(&sum, buf_.data() + e.length, 8);
  if (sum != fnv1a64(buf_.data(), e.length) || !decode(buf_.data(), e.length, header_, r, spare_))
    throw InputError(path_, 0, "", "a record changed since the journal was scanned (is another process writing it?)");
}

}  // namespace ftcmc::campaign
