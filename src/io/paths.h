#pragma once
#include <string>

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
