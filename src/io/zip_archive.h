#pragma once
// Zip archives (an FMU is one), read through libzip: this is the only file that sees libzip. (ZIP_CHECKCONS is not asked: it refuses the
// data descriptors that streaming zip writers such as libarchive emit; each entry's CRC still is.)
#include <cstdint>
#include <string>

namespace ftcmc::io {

/// Unpacks every entry of the archive under `dir` (which exists). Each entry's CRC is checked as it
/// is read. Throws InputError naming the archive for a file that is not a readable zip, a damaged
/// entry, or an entry whose name would land outside `dir` (absolute, "..", a backslash); IoError
/// when `dir` cannot be written. Archives beyond 100,000 entries or 4 GiB unpacked are refused.
void extract_zip(const std::string& archive, const std::string& dir);
/// The same for an archive's bytes already read (`archive` names it in messages): what is unpacked
/// is then exactly what was hashed.
void extract_zip_bytes(const std::string& archive, const std::string& bytes, const std::string& dir);

}  // namespace ftcmc::io
