#pragma once
// The campaign journal: an append-only file of finished runs, each record framed by a magic word, its
// length and a checksum. It is what survives a kill -9 at any moment: a torn last record fails its
// checksum and is dropped on resume. A record damaged in the middle (a flipped bit on disk) is skipped
// by resynchronising on the next intact frame, so every intact record is kept. The final HDF5 file is
// assembled from it.
#include <cstdint>
#include <string>
#include <vector>

#include "campaign/record.h"
#include "util/hash.h"

namespace ftcmc::campaign {

struct JournalHeader {
  std::uint64_t campaign_hash = 0;  ///< of the effective campaign and scenario texts
  std::uint64_t schema_hash = 0;    ///< of the record layout (metric names, channels): another build's journal is refused
  std::string created;              ///< UTC time the campaign started (kept across resumes)
  std::uint32_t dims = 0, variants = 0, channels = 0;
  std::uint64_t run_begin = 0, run_end = 0;  ///< the runs this journal holds: [run_begin, run_end)
};

struct JournalEntry {
  std::uint32_t run = 0, variant = 0;
  std::uint64_t offset = 0;  ///< of the payload
  std::uint32_t length = 0;
};

/// A byte range that held no intact record.
struct JournalDamage {
  std::uint64_t begin = 0, end = 0;
};

/// What a scan found: the header and the index of every intact record (in file order).
struct JournalScan {
  bool empty = false;  ///< 0 bytes, or killed before its header was complete: holds nothing
  JournalHeader header;
  std::vector<JournalEntry> entries;
  std::uint64_t valid_end = 0;         ///< byte offset just after the last intact record
  std::vector<JournalDamage> damaged;  ///< skipped ranges between intact records
  std::uint64_t torn_tail = 0;         ///< bytes after the last intact record (a kill mid-write)
};

/// Scans a journal, streaming (memory is one record plus the index). Throws InputError for a file that
/// is not a journal of this format (its header intact but foreign).
JournalScan scan_journal(const std::string& path);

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

 private:
  int fd_ = -1;
  std::string path_;
  JournalHeader header_;
  std::vector<char> buf_;
};

using ftcmc::fnv1a64;

}  // namespace ftcmc::campaign
