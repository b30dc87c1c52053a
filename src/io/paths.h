#pragma once
#include <memory>
#include <string>
#include <vector>

namespace ftcmc::io {

/// The shipped data folder: $FTCMC_DATA_DIR if set, else <dir of the ftcmc executable>/../share/ftcmc.
/// Both the build tree and an install have this layout, so no source-tree path is ever used.
std::string data_dir();
/// The data folder to use when $FTCMC_DATA_DIR is not set, instead of the one beside the executable:
/// for a library loaded into another program (the Python module). Call before reading files.
void set_data_dir(const std::string& dir);

/// A shipped file by name (data_dir()/subdir/NAME.ext) or any existing path. Throws InputError naming
/// what was tried.
std::string resolve_data_file(const std::string& name_or_path, const std::string& subdir,
                              const std::string& ext, const std::string& what);

std::string parent_dir(const std::string& path);

}  // namespace ftcmc::io

namespace ftcmc::io {

/// Checks an output path before anything is written or removed: its folder exists and is writable;
/// if it exists it is a regular file (never a folder, device or link, which --force would destroy);
/// and it is none of the inputs (a campaign, scenario, aircraft or result file that --force would
/// overwrite). Throws InputError naming `option`.
void check_output_path(const std::string& path, const std::vector<std::string>& inputs, const std::string& option);

/// An exclusive lock, held on the lock file `path`, on the files it guards: a second process that asks
/// for it is refused at once (flock, so the kernel releases it when the holder dies, even by kill -9).
/// The lock file says who holds it; it is removed on release.
class CleanupOnSignal;
class FileLock {
 public:
  /// Throws InputError (naming `guarded`, `option` and the holder) if another process holds it.
  FileLock(const std::string& path, const std::string& guarded, const std::string& option);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_ = -1;
  std::string path_;
  std::unique_ptr<CleanupOnSignal> cleanup_;
};

/// Temporary files "<path>.tmp-<pid>" whose process is gone (a kill during a write). Only those: a
/// live writer's temporary file is never touched.
void remove_stale_temporaries(const std::string& path);

/// "; N kB free on the disk holding it" when that disk has little space left, else "": for the
/// message of a failed write.
std::string free_space_note(const std::string& path);

/// Folders "<prefix><pid>-..." in the temporary directory whose process is gone (a kill -9 left them).
void remove_dead_process_folders(const std::string& prefix);

/// A new folder "<prefix><pid>-XXXXXX" in the temporary directory, made by mkdtemp: mode 0700 and a
/// name no one else had (another user cannot have made it first, or made it a link). Folders of
/// dead processes with the same prefix are removed first. Throws IoError.
std::string make_private_temp_folder(const std::string& prefix);

/// "<path>.tmp-<pid>" of this process.
std::string temporary_path(const std::string& path);

/// The lock file of an output: "<path>.lock".
std::string lock_path(const std::string& out);

/// An output claimed by this process for the claim's life. In this order, so that two writers of one
/// name can never both pass: the path is checked (check_output_path), the output's lock is taken
/// (another writer, whatever its command, is refused at once), then an existing output is refused
/// unless `replace` (--force: the old file stays until the new one is renamed over it), and the
/// temporary files of dead writers of this name are removed. Throws InputError naming `option`.
class OutputClaim {
 public:
  OutputClaim(const std::string& path, const std::vector<std::string>& inputs, const std::string& option, bool replace);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  FileLock lock_;
};

/// The file an edit in place must change, so that the file the user named is the one edited: a
/// symbolic link is followed (the target is edited, the link stays a link); a file with more than one
/// hard link is refused, since a copy renamed over one name would split them. Throws InputError.
std::string edit_target(const std::string& path, const std::string& option);

/// Files and folders this process is writing that a SIGINT, SIGTERM or SIGHUP must not leave behind
/// (a kill -9 cannot be caught: the next writer of the same name removes what a dead process left).
/// install_cleanup_on_signals() sets handlers that remove every registered path (files, then
/// folders, latest first) and then end the process as the signal would have; a handler installed
/// later (a campaign's StopSignals) takes precedence while it lives.
void install_cleanup_on_signals();
class CleanupOnSignal {
 public:
  /// Folder: removed if empty by then (its files registered too); Tree: removed with all it holds.
  enum class Kind { File, Folder, Tree };
  explicit CleanupOnSignal(const std::string& path, Kind kind = Kind::File);
  ~CleanupOnSignal();
  CleanupOnSignal(const CleanupOnSignal&) = delete;
  CleanupOnSignal& operator=(const CleanupOnSignal&) = delete;

 private:
  int slot_ = -1;
};

/// Names ftcmc gives to the files that belong to an output (its journal, lock and temporary files):
/// an output named like one is refused, so that it can never be taken for another output's.
bool is_companion_name(const std::string& path);

}  // namespace ftcmc::io
