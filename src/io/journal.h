#pragma once
// The campaign journal: an append-only file of finished runs, each record framed by its length and
// a checksum. It is what survives a kill -9 at any moment: a torn last record fails its checksum and
// is dropped on resume. The final HDF5 file is assembled from it.
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "campaign/record.h"

namespace ftcmc::io {

struct JournalHeader {
  std::uint64_t campaign_hash = 0;  ///< of the effective campaign and scenario texts
  std::string created;              ///< UTC time the campaign started (kept across resumes)
  std::uint32_t dims = 0, variants = 0, channels = 0;
};

struct JournalEntry {
  std::uint32_t run = 0, variant = 0;
  std::uint64_t offset = 0;  ///< of the payload
  std::uint32_t length = 0;
};

class JournalWriter {
 public:
  /// Creates a journal (fresh) or opens one for appending after `valid_end` (resume; the torn tail,
  /// if any, is cut off).
  JournalWriter(const std::string& path, const JournalHeader& h, bool resume, std::uint64_t valid_end);
  ~JournalWriter();
  void append(const campaign::RunRecord& r);
  /// Flushes to the kernel and to disk.
  void sync();

 private:
  int fd_ = -1;
  std::string path_;
};

/// Reads a journal: its header and the index of every intact record (in file order).
struct JournalScan {
  JournalHeader header;
  std::vector<JournalEntry> entries;
  std::uint64_t valid_end = 0;  ///< byte offset just after the last intact record
};
JournalScan scan_journal(const std::string& path);
campaign::RunRecord read_record(std::ifstream& journal, const JournalEntry& e);

/// A 64-bit FNV-1a-style hash over 8-byte words (the journal's checksum and the campaign hash).
std::uint64_t fnv1a64(const void* data, std::size_t n, std::uint64_t h = 0xCBF29CE484222325ULL);

}  // namespace ftcmc::io
