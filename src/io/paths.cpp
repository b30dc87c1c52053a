#include "io/paths.h"

#include <cstdlib>
#include <filesystem>

#include "util/error.h"

namespace ftcmc::io {

namespace fs = std::filesystem;

std::string data_dir() {
  if (const char* env = std::getenv("FTCMC_DATA_DIR"); env && *env) return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "share/ftcmc";
  return (exe.parent_path().parent_path() / "share" / "ftcmc").lexically_normal().string();
}

std::string resolve_data_file(const std::string& name_or_path, const std::string& subdir,
                              const std::string& ext, const std::string& what) {
  std::error_code ec;
  if (fs::is_regular_file(name_or_path, ec)) return name_or_path;
  const fs::path shipped = fs::path(data_dir()) / subdir / (name_or_path + ext);
  if (name_or_path.find('/') == std::string::npos && fs::is_regular_file(shipped, ec)) return shipped.string();
  throw InputError("", 0, "", "no " + what + " '" + name_or_path + "': not a file, and not a shipped name (looked for " +
                                  shipped.string() + ")");
}

std::string parent_dir(const std::string& path) { return fs::path(path).parent_path().string(); }

}  // namespace ftcmc::io
