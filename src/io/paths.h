#pragma once
#include <string>
#include <vector>

namespace ftcmc::io {

/// The shipped data folder: $FTCMC_DATA_DIR if set, else <dir of the ftcmc executable>/../share/ftcmc.
/// Both the build tree and an install have this layout, so no source-tree path is ever used.
std::string data_dir();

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
};

/// Temporary files "<path>.tmp-<pid>" whose process is gone (a kill during a write). Only those: a
/// live writer's temporary file is never touched.
void remove_stale_temporaries(const std::string& path);

/// "; N kB free on the disk holding it" when that disk has little space left, else "": for the
/// message of a failed write.
std::string free_space_note(const std::string& path);

/// "<path>.tmp-<pid>" of this process.
std::string temporary_path(const std::string& path);

}  // namespace ftcmc::io
