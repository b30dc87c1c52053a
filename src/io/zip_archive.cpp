#include "io/zip_archive.h"

#include <zip.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "util/error.h"

namespace ftcmc::io {

namespace {
constexpr zip_int64_t kMaxEntries = 100000;
constexpr std::uint64_t kMaxBytes = std::uint64_t{4} << 30;

bool safe_name(const std::string& n) {
  if (n.empty() || n[0] == '/' || n.find('\\') != std::string::npos || n.find('\0') != std::string::npos) return false;
  std::size_t start = 0;
  while (start <= n.size()) {
    const std::size_t end = std::min(n.find('/', start), n.size());
    if (n.compare(start, end - start, "..") == 0 && end - start == 2) return false;
    start = end + 1;
  }
  return true;
}
}  // namespace

namespace {
void extract(zip_t* zp, const std::string& archive, const std::string& dir);
InputError unreadable(const std::string& archive, const std::string& why) {
  return InputError(archive, 0, "", "is not a readable zip archive (an FMU is one): " + why);
}
}  // namespace

void extract_zip(const std::string& archive, const std::string& dir) {
  int err = 0;
  const std::unique_ptr<zip_t, int (*)(zip_t*)> z(zip_open(archive.c_str(), ZIP_RDONLY, &err), &zip_close);
  if (!z) {
    zip_error_t e;
    zip_error_init_with_code(&e, err);
    const std::string why = zip_error_strerror(&e);
    zip_error_fini(&e);
    throw unreadable(archive, why);
  }
  extract(z.get(), archive, dir);
}

void extract_zip_bytes(const std::string& archive, const std::string& bytes, const std::string& dir) {
  zip_error_t e;
  zip_error_init(&e);
  zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &e);
  zip_t* z = src ? zip_open_from_source(src, ZIP_RDONLY, &e) : nullptr;
  if (!z) {
    const std::string why = zip_error_strerror(&e);
    zip_error_fini(&e);
    if (src) zip_source_free(src);
    throw unreadable(archive, why);
  }
  zip_error_fini(&e);
  const std::unique_ptr<zip_t, int (*)(zip_t*)> owner(z, &zip_close);  // the archive owns its source now
  extract(z, archive, dir);
}

namespace {
void extract(zip_t* zp, const std::string& archive, const std::string& dir) {
  auto bad = [&](const std::string& why) { return unreadable(archive, why); };
  const zip_int64_t n = zip_get_num_entries(zp, 0);
  if (n < 0 || n > kMaxEntries) throw bad(std::to_string(n) + " entries");
  std::uint64_t total = 0;
  std::vector<char> buf(1 << 16);
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(zp, static_cast<zip_uint64_t>(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME)) throw bad(zip_strerror(zp));
    const std::string name = st.name;
    if (!safe_name(name)) throw bad("entry '" + name + "' would be unpacked outside its folder");
    const std::filesystem::path target = std::filesystem::path(dir) / name;
    std::error_code ec;
    // A folder where an earlier entry put a file, or the reverse, is the archive's fault.
    auto make_folder = [&](const std::filesystem::path& p) {
      std::filesystem::create_directories(p, ec);
      if (!ec) return;
      for (std::filesystem::path q = p; q != std::filesystem::path(dir) && q.has_parent_path(); q = q.parent_path())
        if (std::filesystem::exists(q) && !std::filesystem::is_directory(q)) throw bad("entry '" + name + "' clashes with an earlier entry");
      throw IoError("cannot create " + p.string() + ": " + ec.message());
    };
    if (name.back() == '/') {
      make_folder(target);
      continue;
    }
    make_folder(target.parent_path());
    if (std::filesystem::is_directory(target, ec)) throw bad("entry '" + name + "' clashes with an earlier entry");
    const std::unique_ptr<zip_file_t, int (*)(zip_file_t*)> in(zip_fopen_index(zp, static_cast<zip_uint64_t>(i), 0), &zip_fclose);
    if (!in) throw bad("entry '" + name + "': " + zip_strerror(zp));
    std::ofstream out(target, std::ios::binary);
    if (!out) throw IoError("cannot write " + target.string());
    for (;;) {
      const zip_int64_t got = zip_fread(in.get(), buf.data(), buf.size());
      if (got < 0) throw bad("entry '" + name + "': " + zip_file_strerror(in.get()));
      if (got == 0) break;
      total += static_cast<std::uint64_t>(got);
      if (total > kMaxBytes) throw bad("it unpacks to more than 4 GiB");
      out.write(buf.data(), got);
    }
    out.close();
    if (!out) throw IoError("cannot write " + target.string());
  }
}
}  // namespace

}  // namespace ftcmc::io
