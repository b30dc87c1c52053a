#pragma once
// One writer's hold on a campaign output: the checks before anything is touched (paths, the lock,
// an existing output or journal, --resume against the campaign's hash and layout), the journal the
// completed runs go to, and the HDF5 file assembled from it at the end. The campaign runner and the
// searches (falsify, rare) write through it, so they refuse, resume and survive kills alike.
#include <atomic>
#include <csignal>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "store/journal.h"
#include "store/output.h"
#include "campaign/spec.h"
#include "io/paths.h"
#include "model/aircraft_file.h"
#include "util/bits.h"

namespace ftcmc::campaign {

struct SessionOptions {
  std::string out, command;
  RunRange range;  ///< the runs the journal may hold (a shard's, or a search's evaluation budget)
  bool resume = false, force = false, quiet = false;
  const char* tool = "campaign";  ///< the command, in messages
  std::string simd;               ///< the file's `simd` attribute (empty: none)
};

class OutputSession {
 public:
  /// Accepts the output or throws InputError (a refused invocation: nothing was written or removed)
  /// or IoError. A `--resume` of a complete output leaves it as it is (already_complete()).
  OutputSession(const CampaignSpec& c, const SessionOptions& o);
  ~OutputSession();
  OutputSession(const OutputSession&) = delete;
  OutputSession& operator=(const OutputSession&) = delete;

  bool already_complete() const { return already_complete_; }
  bool resuming() const { return resuming_; }
  /// Which (run, variant) the journal held when the session began: bit (run - begin) * V + variant.
  const Bits& done() const { return done_; }
  long already() const { return static_cast<long>(done_.count()); }
  const JournalHeader& header() const { return header_; }
  const std::string& journal_path() const { return jpath_; }
  JournalWriter& journal() { return *journal_; }
  /// Closes the journal (flushed): after the last record.
  void close_journal();

  /// Writes the output from the journal, for the runs [rows.begin, rows.end) (the session's range by
  /// default), and removes the journal if the file is complete. Throws IoError if it cannot be
  /// written; every record stays in the journal then.
  AssemblyReport assemble(std::optional<RunRange> rows = std::nullopt, const std::function<void(io::H5Writer&)>& add = {});

 private:
  const CampaignSpec& c_;
  SessionOptions o_;
  std::string jpath_;
  CampaignProvenance prov_;
  JournalHeader header_;
  std::unique_ptr<io::FileLock> lock_;
  std::optional<JournalWriter> journal_;
  Bits done_;
  bool already_complete_ = false, resuming_ = false;
};

/// SIGINT/SIGTERM ask a campaign or search to stop (stop_requested()): the work in hand finishes, the
/// completed runs are kept. The handler stays installed for this object's life, so a second signal
/// during the final write cannot cut it short; it is only acknowledged.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};
bool stop_requested();
/// Stops the work as a signal would (a failed journal write).
void request_stop();

/// The lock file that belongs to an output file (io::lock_path; its journal: journal_path).
std::string lock_path(const std::string& out);

/// The histories' codec an interrupted flight of `out` was written in (its journal's, else a
/// partial file's tables), or nullopt (nothing to resume, or nothing that says). A resume goes on in
/// it: the codec changes no result, and a journal of a build with another default stays resumable.
std::optional<int> resumed_history_codec(const std::string& out);

}  // namespace ftcmc::campaign
