#pragma once
// The campaign journal: an append-only file of finished runs, each record framed by a magic word, its
// length and a checksum. It is what survives a kill -9 at any moment: a torn last record fails its
// checksum and is dropped on resume. A record damaged in the middle (a flipped bit on disk) is skipped
// by resynchronising on the next intact frame, so every intact record is kept. The final HDF5 file is
// assembled from it.
#include <cstdint>
#include <string>
#include <vector>

#include "store/record.h"
#include "util/function_ref.h"
#include "util/hash.h"

namespace ftcmc::campaign {

struct JournalHeader {
  std::uint64_t campaign_hash = 0;  ///< of the effective campaign and scenario texts
  std::uint64_t schema_hash = 0;    ///< of the record layout (metric names, channels): another build's journal is refused
  std::string created;              ///< UTC time the campaign started (kept across resumes)
  std::uint32_t dims = 0, variants = 0, channels = 0;
  std::uint32_t history_width = 0;  ///< samples of an encoded history row
  std::int32_t history_level = 1;   ///< its codec (io/chunk_codec.h: kSzip or a deflate level)
  std::uint64_t run_begin = 0, run_end = 0;  ///< the runs this journal holds: [run_begin, run_end)
  std::uint32_t extra = 0;          ///< extra columns per record (a search's design coordinates, level, chain)
};

struct JournalEntry {
  std::uint32_t run = 0, variant = 0;
  std::uint64_t offset = 0;  ///< of the payload
  std::uint32_t length = 0;
  std::uint32_t samples = 0;  ///< history length of the record
};

/// A byte range that held no intact record.
struct JournalDamage {
  std::uint64_t begin = 0, end = 0;
};

/// What a scan found: the header, where the intact records are, and (for the collecting scan) their
/// index in file order.
struct JournalScan {
  bool empty = false;  ///< 0 bytes, or killed before its header was complete: holds nothing
  JournalHeader header;
  std::uint64_t first = 0;             ///< byte offset of the first record
  std::uint64_t valid_end = 0;         ///< byte offset just after the last intact record
  std::uint64_t records = 0;           ///< intact records
  std::vector<JournalDamage> damaged;  ///< skipped ranges between intact records, in file order
  std::uint64_t torn_tail = 0;         ///< bytes after the last intact record (a kill mid-write)
  std::vector<JournalEntry> entries;   ///< filled by scan_journal(path) only
};

/// Scans a journal, streaming: each intact record's entry goes to `visit` in file order, and memory is
/// one record whatever the journal's size. Throws InputError for a file that is not a journal of this
/// format (its header intact but foreign, or damaged).
JournalScan scan_journal(const std::string& path, FunctionRef<void(const JournalEntry&)> visit);
/// The same, collecting the entries (for tests and small journals).
JournalScan scan_journal(const std::string& path);
/// The header alone (empty, header and first filled; nothing else read).
JournalScan scan_journal_header(const std::string& path);

/// The intact records of a scanned journal walked again in file order, from their frames alone (the
/// scan found them intact and they are not checked again): for passes over a journal that must not
/// hold its index in memory. The journal must not change in between (the campaign's lock sees to it).
class JournalWalk {
 public:
  JournalWalk(const std::string& path, const JournalScan& scan);
  ~JournalWalk();
  JournalWalk(const JournalWalk&) = delete;
  JournalWalk& operator=(const JournalWalk&) = delete;
  /// Back to the first record.
  void rewind();
  /// The next record's entry (its samples left 0); false after the last.
  bool next(JournalEntry& e);

 private:
  int fd_ = -1;
  std::string path_;
  const JournalScan& scan_;
  std::uint64_t pos_ = 0;
  std::size_t damage_ = 0;
};

class JournalWriter {
 public:
  /// Creates a journal (fresh) or opens one for appending after `valid_end` (resume; the torn tail,
  /// if any, is cut off). Throws IoError if the file cannot be written.
  JournalWriter(const std::string& path, const JournalHeader& h, bool resume, std::uint64_t valid_end);
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;
  /// One write(2) per record: once it returns, the kernel has the record even if the process dies.
  /// Throws IoError (disk full, I/O error); the records before stay intact.
  void append(const campaign::RunRecord& r);
  /// Flushes to the disk.
  void sync();

 private:
  int fd_ = -1;
  std::string path_;
  std::vector<char> buf_;
};

/// Reads records by the index of a scan.
class JournalReader {
 public:
  JournalReader(const std::string& path, const JournalHeader& h);
  ~JournalReader();
  JournalReader(const JournalReader&) = delete;
  JournalReader& operator=(const JournalReader&) = delete;
  /// The record (validated against the header); throws InputError if it changed since the scan.
  campaign::RunRecord read(const JournalEntry& e);
  /// The same into r, reusing its memory and that of the histories read before (an assembly reads
  /// the records block after block into the same slots).
  void read(const JournalEntry& e, campaign::RunRecord& r);

 private:
  int fd_ = -1;
  std::string path_;
  JournalHeader header_;
  std::vector<char> buf_;
  std::vector<std::vector<std::vector<char>>> spare_;  ///< histories' buffers of records that had one
};

using ftcmc::fnv1a64;

/// The journal that belongs to an output file: "<out>.journal".
inline std::string journal_path(const std::string& out) { return out + ".journal"; }

}  // namespace ftcmc::campaign
