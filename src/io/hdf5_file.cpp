#include "io/hdf5_file.h"

#include <hdf5.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "io/chunk_codec.h"
#include "io/paths.h"
#include "util/error.h"

namespace ftcmc::io {

namespace {

// The innermost message on HDF5's error stack: it carries errno's text ("No space left on device")
// where the failure was the system's.
herr_t innermost(unsigned n, const H5E_error2_t* e, void* out) {
  auto* s = static_cast<std::string*>(out);
  if (n == 0 && e->desc) *s = e->desc;
  return 0;
}
std::string h5_error_text() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, innermost, &s);
  H5Eclear2(H5E_DEFAULT);
  return s.empty() ? "" : " (" + s + ")";
}

// Writing: a failure is the disk's or the system's (IoError, exit code 4 in the CLI).
void h5check(long long rc, const std::string& what) {
  if (rc < 0) throw IoError("HDF5: " + what + " failed" + h5_error_text());
}

// Reading: a failure means the file is not what it should be.
void h5read_check(long long rc, const std::string& file, const std::string& what) {
  if (rc < 0) throw InputError(file, 0, "", "cannot read " + what + h5_error_text());
}

// HDF5 prints its error stack to stderr by default; failures are reported by exceptions instead.
// Its internal free lists keep every block they ever held (heaptrack: ~10 MB after 12,000
// simulations, growing with the file); bounded lists keep memory flat in the number of runs.
// HDF5's exit-time cleanup flushes every file still open; after a failed close (disk full) that
// flush crashes the process (seen with 1.10.8), so it is turned off: every handle is closed here.
struct SilenceErrors {
  SilenceErrors() {
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    H5set_free_list_limits(1 << 20, 1 << 18, 1 << 20, 1 << 18, 1 << 20, 1 << 18);
  }
};
const SilenceErrors silence_errors;

void write_string_attr(hid_t obj, const std::string& name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<std::size_t>(value.size(), 1));
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const hid_t attr = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  h5check(attr, "create attribute " + name);
  const std::string padded = value.empty() ? std::string(1, '\0') : value;
  h5check(H5Awrite(attr, type, padded.data()), "write attribute " + name);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

template <class T>
void write_scalar_attr(hid_t obj, const std::string& name, hid_t type, T value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  const hid_t attr = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  h5check(attr, "create attribute " + name);
  h5check(H5Awrite(attr, type, &value), "write attribute " + name);
  H5Aclose(attr);
  H5Sclose(space);
}

// The filters of a codec (io/chunk_codec.h): SZIP alone, or shuffle then deflate at its level.
hid_t make_dcpl(hsize_t chunk_rows, hsize_t chunk_cols, int rank, int codec) {
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  hsize_t chunk[2] = {chunk_rows, chunk_cols};
  H5Pset_chunk(dcpl, rank, chunk);
  if (codec == kSzip) {
    h5check(H5Pset_szip(dcpl, H5_SZIP_NN_OPTION_MASK, kSzipPixelsPerBlock), "set the szip filter (this HDF5 has no szip encoder?)");
    return dcpl;
  }
  H5Pset_shuffle(dcpl);
  if (codec > 0) H5Pset_deflate(dcpl, static_cast<unsigned>(codec));
  return dcpl;
}

void parent_groups(H5Writer& w, const std::string& path) {
  const auto slash = path.rfind('/');
  if (slash != std::string::npos && slash > 0) w.group(path.substr(0, slash));
}

hid_t string_type(std::size_t len) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(len, 1));
  H5Tset_strpad(t, H5T_STR_NULLPAD);
  return t;
}

// A 1-D numeric dataset with units and long_name; `compress`: chunked with shuffle + deflate 4 when
// not empty, else contiguous.
template <class T>
void write_1d(hid_t file, H5Writer& w, const std::string& path, hid_t file_type, hid_t mem_type, const std::vector<T>& data,
              const std::string& units, const std::string& long_name, bool compress) {
  parent_groups(w, path);
  const hsize_t n = data.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t dcpl = compress && n > 0 ? make_dcpl(std::min<hsize_t>(n, 8192), 0, 1, 4) : H5Pcreate(H5P_DATASET_CREATE);
  const hid_t ds = H5Dcreate2(file, path.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  h5check(ds, "create dataset " + path);
  if (n > 0) h5check(H5Dwrite(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + path);
  write_string_attr(ds, "units", units);
  write_string_attr(ds, "long_name", long_name);
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
}

// Opens an object of the file ("/" for the root), hands it to f, closes it.
template <class F>
void with_object(hid_t file, const std::string& object, F&& f) {
  const hid_t obj = H5Oopen(file, object.c_str(), H5P_DEFAULT);
  h5check(obj, "open " + object);
  f(obj);
  H5Oclose(obj);
}
}  // namespace

namespace {
// Copies a file's bytes; "" on success, else why it failed (errno's text: std::filesystem's copy
// reports success for a short write on a full disk).
std::string copy_file_contents(const std::string& from, const std::string& to) {
  const int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) return std::string("cannot read it: ") + std::strerror(errno);
  const int out = ::open(to.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0) {
    const int e = errno;
    ::close(in);
    return std::strerror(e);
  }
  std::string why;
  std::vector<char> buf(1 << 20);
  for (;;) {
    const ssize_t n = ::read(in, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      why = std::string("reading it: ") + std::strerror(errno);
      break;
    }
    if (n == 0) break;
    for (ssize_t done = 0; done < n;) {
      const ssize_t w = ::write(out, buf.data() + done, static_cast<std::size_t>(n - done));
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        why = w < 0 ? std::strerror(errno) : "no space written";
        break;
      }
      done += w;
    }
    if (!why.empty()) break;
  }
  if (::close(out) != 0 && why.empty()) why = std::strerror(errno);
  ::close(in);
  return why;
}
}  // namespace

H5Writer::H5Writer(const std::string& path) : path_(path) {
  tmp_ = temporary_path(path);
  cleanup_ = std::make_unique<CleanupOnSignal>(tmp_);
  // A bounded metadata cache (HDF5's adaptive default may grow to 32 MiB with the file): memory then
  // stays flat in the number of runs written.
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5AC_cache_config_t mdc;
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  H5Pget_mdc_config(fapl, &mdc);
  mdc.set_initial_size = 1;
  mdc.initial_size = 1 << 20;
  mdc.max_size = 4 << 20;
  mdc.min_size = 1 << 20;
  H5Pset_mdc_config(fapl, &mdc);
  file_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (file_ < 0) throw IoError("cannot create HDF5 file '" + tmp_ + "'" + h5_error_text() + free_space_note(tmp_));
}

H5Writer::H5Writer(const std::string& path, Edit) : path_(path) {
  tmp_ = temporary_path(path);
  cleanup_ = std::make_unique<CleanupOnSignal>(tmp_);
  if (const std::string why = copy_file_contents(path, tmp_); !why.empty()) {
    std::remove(tmp_.c_str());
    throw IoError("cannot copy '" + path + "' to '" + tmp_ + "' to edit it: " + why + free_space_note(tmp_) + "; the file is unchanged");
  }
  file_ = H5Fopen(tmp_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file_ < 0) {
    std::remove(tmp_.c_str());
    throw InputError(path, 0, "", "cannot open the file for editing" + h5_error_text());
  }
}

void H5Writer::remove(const std::string& path) {
  if (H5Lexists(file_, path.c_str(), H5P_DEFAULT) > 0) h5check(H5Ldelete(file_, path.c_str(), H5P_DEFAULT), "remove " + path);
  H5Eclear2(H5E_DEFAULT);
}

H5Writer::~H5Writer() {
  if (file_ >= 0) {
    H5Fclose(file_);  // once, whatever it returns: a second close of a failed handle crashes HDF5
    file_ = -1;
    std::remove(tmp_.c_str());
  }
  cleanup_.reset();
}

void H5Writer::group(const std::string& path) {
  std::string partial;
  std::size_t pos = 1;
  while (pos <= path.size()) {
    const std::size_t next = path.find('/', pos);
    partial = path.substr(0, next == std::string::npos ? path.size() : next);
    if (!partial.empty() && partial != "/" && H5Lexists(file_, partial.c_str(), H5P_DEFAULT) <= 0) {
      const hid_t g = H5Gcreate2(file_, partial.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      h5check(g, "create group " + partial);
      H5Gclose(g);
    }
    if (next == std::string::npos) break;
    pos = next + 1;
  }
}

void H5Writer::dataset(const std::string& path, const std::vector<double>& data, const std::string& units,
                       const std::string& long_name) {
  write_1d(file_, *this, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, data, units, long_name, true);
}


void H5Writer::dataset_int(const std::string& path, const std::vector<std::int64_t>& data, const std::string& units,
                           const std::string& long_name) {
  write_1d(file_, *this, path, H5T_STD_I64LE, H5T_NATIVE_INT64, data, units, long_name, false);
}

void H5Writer::dataset_strings(const std::string& path, const std::vector<std::string>& data, const std::string& long_name) {
  parent_groups(*this, path);
  std::size_t len = 1;
  for (const auto& v : data) len = std::max(len, v.size());
  std::vector<char> buf(len * data.size(), '\0');
  for (std::size_t i = 0; i < data.size(); ++i) std::copy(data[i].begin(), data[i].end(), buf.begin() + i * len);
  const hsize_t n = data.size();
  const hid_t type = string_type(len);
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t ds = H5Dcreate2(file_, path.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  h5check(ds, "create dataset " + path);
  if (n > 0) h5check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "write " + path);
  write_string_attr(ds, "long_name", long_name);
  H5Dclose(ds);
  H5Sclose(space);
  H5Tclose(type);
}

void H5Writer::dataset_2d(const std::string& path, const std::vector<double>& data, std::size_t rows, std::size_t cols,
                          const std::string& units, const std::string& long_name) {
  parent_groups(*this, path);
  const hsize_t dims[2] = {rows, cols};
  const hid_t space = H5Screate_simple(2, dims, nullptr);
  const hid_t ds = H5Dcreate2(file_, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  h5check(ds, "create dataset " + path);
  if (rows * cols > 0) h5check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + path);
  write_string_attr(ds, "units", units);
  write_string_attr(ds, "long_name", long_name);
  H5Dclose(ds);
  H5Sclose(space);
}

H5Writer::Column H5Writer::column(const std::string& path, ColumnType type, const std::string& units,
                                  const std::string& long_name, std::size_t strlen) {
  parent_groups(*this, path);
  Column c;
  const hsize_t zero = 0, unlimited = H5S_UNLIMITED;
  const hid_t space = H5Screate_simple(1, &zero, &unlimited);
  const hid_t dcpl = make_dcpl(4096, 0, 1, 4);
  hid_t ftype = H5T_IEEE_F64LE;
  if (type == ColumnType::Int64) ftype = H5T_STD_I64LE;
  if (type == ColumnType::String) {
    c.type_ = string_type(strlen);
    c.strlen_ = std::max<std::size_t>(strlen, 1);
    ftype = c.type_;
  } else {
    c.type_ = H5Tcopy(type == ColumnType::Int64 ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE);
  }
  // Cache only the chunk being filled (two chunks of room): HDF5's default 1 MiB per dataset kept
  // every chunk of a column until 1 MiB, so memory grew with the number of rows.
  const std::size_t elem = type == ColumnType::String ? c.strlen_ : 8;
  const hid_t dapl = H5Pcreate(H5P_DATASET_ACCESS);
  H5Pset_chunk_cache(dapl, 521, 2 * 4096 * elem, 1.0);
  c.ds_ = H5Dcreate2(file_, path.c_str(), ftype, space, H5P_DEFAULT, dcpl, dapl);
  H5Pclose(dapl);
  h5check(c.ds_, "create column " + path);
  if (type != ColumnType::String) write_string_attr(c.ds_, "units", units);
  write_string_attr(c.ds_, "long_name", long_name);
  H5Pclose(dcpl);
  H5Sclose(space);
  return c;
}

namespace {
void append_raw(hid_t ds, hid_t memtype, unsigned long long& n, const void* data, std::size_t count) {
  if (count == 0) return;
  const hsize_t newsize = n + count;
  h5check(H5Dset_extent(ds, &newsize), "extend column");
  const hid_t fspace = H5Dget_space(ds);
  const hsize_t start = n, cnt = count;
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &start, nullptr, &cnt, nullptr);
  const hid_t mspace = H5Screate_simple(1, &cnt, nullptr);
  h5check(H5Dwrite(ds, memtype, mspace, fspace, H5P_DEFAULT, data), "append column");
  H5Sclose(mspace);
  H5Sclose(fspace);
  n = newsize;
}
}  // namespace

void H5Writer::Column::append(const double* v, std::size_t n) { append_raw(ds_, type_, n_, v, n); }
void H5Writer::Column::append_int(const std::int64_t* v, std::size_t n) { append_raw(ds_, type_, n_, v, n); }
void H5Writer::Column::append_strings(const std::vector<std::string>& v) {
  std::vector<char> buf(strlen_ * v.size(), '\0');
  for (std::size_t i = 0; i < v.size(); ++i)
    std::copy(v[i].begin(), v[i].begin() + std::min(v[i].size(), strlen_), buf.begin() + i * strlen_);
  append_raw(ds_, type_, n_, buf.data(), v.size());
}
void H5Writer::Column::close() {
  if (ds_ >= 0) H5Dclose(ds_);
  if (type_ >= 0) H5Tclose(type_);
  ds_ = type_ = -1;
}

H5Writer::Table H5Writer::table(const std::string& path, std::size_t cols, const std::string& units,
                                const std::string& long_name, int deflate, std::size_t chunk_rows) {
  parent_groups(*this, path);
  Table t;
  t.cols_ = cols;
  const hsize_t dims[2] = {0, cols}, maxd[2] = {H5S_UNLIMITED, cols};
  const hid_t space = H5Screate_simple(2, dims, maxd);
  const hid_t dcpl = make_dcpl(std::max<hsize_t>(chunk_rows, 1), std::max<hsize_t>(cols, 1), 2, deflate);
  // Rows arrive as whole chunks: no chunk cache, each block is compressed and written straight away.
  const hid_t dapl = H5Pcreate(H5P_DATASET_ACCESS);
  H5Pset_chunk_cache(dapl, 0, 0, 1.0);
  t.ds_ = H5Dcreate2(file_, path.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, dapl);
  H5Pclose(dapl);
  h5check(t.ds_, "create table " + path);
  write_string_attr(t.ds_, "units", units);
  write_string_attr(t.ds_, "long_name", long_name);
  H5Pclose(dcpl);
  H5Sclose(space);
  return t;
}

void H5Writer::Table::append_rows(const float* v, std::size_t rows) {
  if (rows == 0 || cols_ == 0) return;
  if (n_ + rows > cap_) {
    cap_ = n_ + rows;
    const hsize_t newsize[2] = {cap_, cols_};
    h5check(H5Dset_extent(ds_, newsize), "extend table");
  }
  const hid_t fspace = H5Dget_space(ds_);
  const hsize_t start[2] = {n_, 0}, cnt[2] = {rows, cols_};
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, cnt, nullptr);
  const hid_t mspace = H5Screate_simple(2, cnt, nullptr);
  h5check(H5Dwrite(ds_, H5T_NATIVE_FLOAT, mspace, fspace, H5P_DEFAULT, v), "append table rows");
  H5Sclose(mspace);
  H5Sclose(fspace);
  n_ += rows;
}
void H5Writer::Table::append_encoded_row(const std::vector<char>& chunk) {
  // The extent grows 256 rows at a time (each H5Dset_extent rewrites metadata) and is cut to the
  // rows written at close.
  if (n_ == cap_) {
    cap_ += 256;
    const hsize_t newsize[2] = {cap_, cols_};
    h5check(H5Dset_extent(ds_, newsize), "extend table");
  }
  const hsize_t offset[2] = {n_, 0};
  h5check(H5Dwrite_chunk(ds_, H5P_DEFAULT, 0, offset, chunk.size(), chunk.data()), "write an encoded chunk");
  ++n_;
}

void H5Writer::Table::close() {
  if (ds_ >= 0 && cap_ > n_) {
    const hsize_t size[2] = {n_, cols_};
    H5Dset_extent(ds_, size);
    cap_ = n_;
  }
  if (ds_ >= 0) H5Dclose(ds_);
  ds_ = -1;
}

void H5Writer::attribute(const std::string& object, const std::string& name, const std::string& value) {
  with_object(file_, object, [&](hid_t obj) { write_string_attr(obj, name, value); });
}

void H5Writer::attribute(const std::string& object, const std::string& name, double value) {
  with_object(file_, object, [&](hid_t obj) { write_scalar_attr(obj, name, H5T_NATIVE_DOUBLE, value); });
}

void H5Writer::attribute(const std::string& object, const std::string& name, std::int64_t value) {
  with_object(file_, object, [&](hid_t obj) { write_scalar_attr(obj, name, H5T_NATIVE_INT64, value); });
}

std::size_t H5Writer::length(const std::string& path) {
  H5Fflush(file_, H5F_SCOPE_LOCAL);
  const hid_t ds = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  h5check(ds, "open " + path);
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  H5Sclose(space);
  H5Dclose(ds);
  return static_cast<std::size_t>(n);
}

void H5Writer::read_block(const std::string& path, std::size_t offset, std::size_t count, double* out) {
  if (count == 0) return;
  const hid_t ds = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  h5check(ds, "open " + path);
  const hid_t fspace = H5Dget_space(ds);
  const hsize_t off = offset, cnt = count;
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &off, nullptr, &cnt, nullptr);
  const hid_t mspace = H5Screate_simple(1, &cnt, nullptr);
  const herr_t rc = H5Dread(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, out);
  H5Sclose(mspace);
  H5Sclose(fspace);
  H5Dclose(ds);
  h5check(rc, "read " + path);
}

void H5Writer::commit() {
  const herr_t rc = H5Fclose(file_);
  file_ = -1;
  if (rc < 0) {
    const std::string why = h5_error_text() + free_space_note(path_);  // before the space is freed
    std::remove(tmp_.c_str());
    throw IoError("cannot write '" + path_ + "': closing it failed" + why);
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw IoError("cannot rename '" + tmp_ + "' to '" + path_ + "': " + ec.message());
  }
  cleanup_.reset();
}

// ---- Reading ----------------------------------------------------------------------------------
// Every file read is untrusted: it may be truncated, foreign, or edited. Each read checks that the
// object exists, has the rank and type class asked for, and a size that fits memory, and says which
// file and object it was when not.

namespace {
constexpr hsize_t kMaxReadElements = hsize_t{1} << 31;

struct Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Handle() {
    if (id >= 0) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
};
}  // namespace

H5Reader::H5Reader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path, 0, "", "no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, 0, "", "not a regular file");
  const htri_t is = H5Fis_hdf5(path.c_str());
  H5Eclear2(H5E_DEFAULT);
  if (is <= 0) throw InputError(path, 0, "", "not an HDF5 file, or truncated (no HDF5 signature)");
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) throw InputError(path, 0, "", "truncated or damaged HDF5 file: it cannot be opened" + h5_error_text());
}

H5Reader::~H5Reader() {
  if (file_ >= 0) H5Fclose(file_);
}

bool H5Reader::has(const std::string& path) const {
  // H5Lexists needs every parent to exist: walk the path down.
  std::size_t pos = 0;
  while ((pos = path.find('/', pos + 1)) != std::string::npos)
    if (H5Lexists(file_, path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return H5Eclear2(H5E_DEFAULT), false;
  const bool ok = path == "/" || H5Lexists(file_, path.c_str(), H5P_DEFAULT) > 0;
  H5Eclear2(H5E_DEFAULT);
  return ok;
}

hid_t H5Reader::open_dataset(const std::string& path, int rank, hsize_t* dims) const {
  if (!has(path)) throw InputError(path_, 0, "", "no dataset " + path);
  const hid_t ds = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  h5read_check(ds, path_, path);
  const Handle space(H5Dget_space(ds), H5Sclose);
  const int r = H5Sget_simple_extent_ndims(space.id);
  if (r != rank) {
    H5Dclose(ds);
    throw InputError(path_, 0, "", path + " has rank " + std::to_string(r) + ", expected " + std::to_string(rank));
  }
  H5Sget_simple_extent_dims(space.id, dims, nullptr);
  hsize_t n = 1;
  for (int i = 0; i < rank; ++i) n *= dims[i];
  if (n > kMaxReadElements) {
    H5Dclose(ds);
    throw InputError(path_, 0, "", path + " claims " + std::to_string(n) + " elements, more than any ftcmc file holds");
  }
  return ds;
}

std::size_t H5Reader::length(const std::string& path) const {
  hsize_t n = 0;
  const Handle ds(open_dataset(path, 1, &n), H5Dclose);
  return static_cast<std::size_t>(n);
}

namespace {
template <class T>
void read_numeric_block(hid_t ds, const std::string& file, const std::string& path, hid_t memtype, hsize_t offset,
                        hsize_t count, T* out) {
  const Handle type(H5Dget_type(ds), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id);
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw InputError(file, 0, "", path + " is not numeric");
  if (count == 0) return;
  const Handle fspace(H5Dget_space(ds), H5Sclose);
  H5Sselect_hyperslab(fspace.id, H5S_SELECT_SET, &offset, nullptr, &count, nullptr);
  const Handle mspace(H5Screate_simple(1, &count, nullptr), H5Sclose);
  h5read_check(H5Dread(ds, memtype, mspace.id, fspace.id, H5P_DEFAULT, out), file, path);
}
}  // namespace

std::vector<double> H5Reader::doubles(const std::string& path) const {
  hsize_t n = 0;
  const Handle ds(open_dataset(path, 1, &n), H5Dclose);
  std::vector<double> out(n);
  read_numeric_block(ds.id, path_, path, H5T_NATIVE_DOUBLE, 0, n, out.data());
  return out;
}

std::vector<double> H5Reader::doubles_2d(const std::string& path, std::size_t& rows, std::size_t& cols) const {
  hsize_t dims[2] = {0, 0};
  const Handle ds(open_dataset(path, 2, dims), H5Dclose);
  const Handle type(H5Dget_type(ds.id), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.id);
  if (cls != H5T_INTEGER && cls != H5T_FLOAT) throw InputError(path_, 0, "", path + " is not numeric");
  rows = dims[0];
  cols = dims[1];
  std::vector<double> out(rows * cols);
  if (!out.empty()) h5read_check(H5Dread(ds.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), path_, path);
  return out;
}

std::vector<std::int64_t> H5Reader::ints(const std::string& path) const {
  hsize_t n = 0;
  const Handle ds(open_dataset(path, 1, &n), H5Dclose);
  // Integers only: a float column converted to int64 would silently truncate 2.5 to 2.
  const Handle type(H5Dget_type(ds.id), H5Tclose);
  if (H5Tget_class(type.id) != H5T_INTEGER) throw InputError(path_, 0, "", path + " is not an integer dataset");
  std::vector<std::int64_t> out(n);
  read_numeric_block(ds.id, path_, path, H5T_NATIVE_INT64, 0, n, out.data());
  return out;
}

void H5Reader::read_doubles(const std::string& path, std::size_t offset, std::size_t count, double* out) const {
  hsize_t n = 0;
  const Handle ds(open_dataset(path, 1, &n), H5Dclose);
  if (offset + count > n) throw InputError(path_, 0, "", path + " is shorter than the rows asked for");
  read_numeric_block(ds.id, path_, path, H5T_NATIVE_DOUBLE, offset, count, out);
}

std::vector<std::string> H5Reader::strings(const std::string& path) const { return read_strings(path, 0, length(path)); }

std::vector<std::string> H5Reader::read_strings(const std::string& path, std::size_t offset, std::size_t count) const {
  hsize_t n = 0;
  const Handle ds(open_dataset(path, 1, &n), H5Dclose);
  const Handle type(H5Dget_type(ds.id), H5Tclose);
  if (H5Tget_class(type.id) != H5T_STRING || H5Tis_variable_str(type.id) > 0)
    throw InputError(path_, 0, "", path + " is not a fixed-length string dataset");
  if (offset + count > n) throw InputError(path_, 0, "", path + " is shorter than the rows asked for");
  const std::size_t len = H5Tget_size(type.id);
  if (len == 0 || len > (1u << 20) || count * len > kMaxReadElements) throw InputError(path_, 0, "", path + " has an implausible string size");
  std::vector<char> buf(len * count);
  if (count > 0) {
    const Handle fspace(H5Dget_space(ds.id), H5Sclose);
    const hsize_t off = offset, cnt = count;
    H5Sselect_hyperslab(fspace.id, H5S_SELECT_SET, &off, nullptr, &cnt, nullptr);
    const Handle mspace(H5Screate_simple(1, &cnt, nullptr), H5Sclose);
    h5read_check(H5Dread(ds.id, type.id, mspace.id, fspace.id, H5P_DEFAULT, buf.data()), path_, path);
  }
  std::vector<std::string> out(count);
  for (std::size_t i = 0; i < count; ++i) {
    const char* p = buf.data() + i * len;
    out[i].assign(p, std::find(p, p + len, '\0'));
  }
  return out;
}

std::pair<std::size_t, std::size_t> H5Reader::shape2(const std::string& path) const {
  hsize_t d[2] = {0, 0};
  const Handle ds(open_dataset(path, 2, d), H5Dclose);
  return {static_cast<std::size_t>(d[0]), static_cast<std::size_t>(d[1])};
}

void H5Reader::read_row(const std::string& path, std::size_t row, std::size_t cols, float* out) const {
  hsize_t d[2] = {0, 0};
  const Handle ds(open_dataset(path, 2, d), H5Dclose);
  if (row >= d[0] || cols != d[1]) throw InputError(path_, 0, "", path + " has no row " + std::to_string(row) + " of " + std::to_string(cols) + " values");
  const Handle type(H5Dget_type(ds.id), H5Tclose);
  if (H5Tget_class(type.id) != H5T_FLOAT) throw InputError(path_, 0, "", path + " is not a float table");
  if (cols == 0) return;
  const Handle fspace(H5Dget_space(ds.id), H5Sclose);
  const hsize_t off[2] = {row, 0}, cnt[2] = {1, cols};
  H5Sselect_hyperslab(fspace.id, H5S_SELECT_SET, off, nullptr, cnt, nullptr);
  const Handle mspace(H5Screate_simple(2, cnt, nullptr), H5Sclose);
  h5read_check(H5Dread(ds.id, H5T_NATIVE_FLOAT, mspace.id, fspace.id, H5P_DEFAULT, out), path_, path);
}

std::optional<int> H5Reader::row_codec(const std::string& path) const {
  hsize_t d[2] = {0, 0};
  const Handle ds(open_dataset(path, 2, d), H5Dclose);
  const Handle dcpl(H5Dget_create_plist(ds.id), H5Pclose);
  if (H5Pget_layout(dcpl.id) != H5D_CHUNKED) return std::nullopt;
  hsize_t chunk[2] = {0, 0};
  if (H5Pget_chunk(dcpl.id, 2, chunk) != 2 || chunk[0] != 1 || chunk[1] != d[1]) return std::nullopt;
  const int n = H5Pget_nfilters(dcpl.id);
  unsigned flags = 0, cd[8] = {};
  std::size_t ncd = 8;
  const H5Z_filter_t first = n >= 1 ? H5Pget_filter2(dcpl.id, 0, &flags, &ncd, cd, 0, nullptr, nullptr) : H5Z_FILTER_NONE;
  if (n == 1 && first == H5Z_FILTER_SZIP) {
    // Chunks pass between files only where HDF5 decodes them with the parameters they were coded with.
    const SzipParams p = szip_params(static_cast<std::size_t>(d[1]));
    const bool ours = ncd == 4 && cd[0] == p.mask && cd[1] == p.pixels_per_block && cd[2] == p.bits_per_pixel && cd[3] == p.pixels_per_scanline;
    return ours ? std::optional<int>(kSzip) : std::nullopt;
  }
  if (first != H5Z_FILTER_SHUFFLE) return std::nullopt;
  if (n == 1) return 0;
  ncd = 8;
  if (n != 2 || H5Pget_filter2(dcpl.id, 1, &flags, &ncd, cd, 0, nullptr, nullptr) != H5Z_FILTER_DEFLATE || ncd < 1 || cd[0] < 1 || cd[0] > 9)
    return std::nullopt;
  return static_cast<int>(cd[0]);
}

bool H5Reader::has_row_chunks(const std::string& path, int codec) const { return row_codec(path) == codec; }

void H5Reader::read_encoded_row(const std::string& path, std::size_t row, std::size_t max_bytes, std::vector<char>& out) const {
  hsize_t d[2] = {0, 0};
  const Handle ds(open_dataset(path, 2, d), H5Dclose);
  if (row >= d[0]) throw InputError(path_, 0, "", path + " has no row " + std::to_string(row));
  const hsize_t offset[2] = {row, 0};
  hsize_t bytes = 0;
  h5read_check(H5Dget_chunk_storage_size(ds.id, offset, &bytes), path_, path);
  if (bytes == 0 || bytes > max_bytes) throw InputError(path_, 0, "", path + " row " + std::to_string(row) + " has an implausible chunk size");
  out.resize(bytes);
  std::uint32_t mask = 0;
  h5read_check(H5Dread_chunk(ds.id, H5P_DEFAULT, offset, &mask, out.data()), path_, path);
  if (mask != 0) throw InputError(path_, 0, "", path + " row " + std::to_string(row) + " skipped a filter");
}

namespace {
// Opens attribute `name` of `object` and hands its id, type and space to `read`; nullopt if the
// attribute is missing.
template <class Read>
std::optional<std::string> with_attribute(hid_t file, const std::string& path, const std::string& object, const std::string& name,
                                          Read read) {
  const Handle obj(H5Oopen(file, object.c_str(), H5P_DEFAULT), H5Oclose);
  h5read_check(obj.id, path, object);
  const htri_t ex = H5Aexists(obj.id, name.c_str());
  H5Eclear2(H5E_DEFAULT);
  if (ex <= 0) return std::nullopt;
  const Handle attr(H5Aopen(obj.id, name.c_str(), H5P_DEFAULT), H5Aclose);
  h5read_check(attr.id, path, "attribute " + name);
  const Handle type(H5Aget_type(attr.id), H5Tclose);
  const Handle space(H5Aget_space(attr.id), H5Sclose);
  return read(attr.id, type.id, space.id);
}

// A scalar fixed-length string attribute (what the writer writes), refused otherwise.
std::string string_attribute(hid_t attr, hid_t type, hid_t space, const std::string& path, const std::string& object, const std::string& name) {
  if (H5Tget_class(type) != H5T_STRING || H5Tis_variable_str(type) > 0 || H5Sget_simple_extent_npoints(space) != 1)
    throw InputError(path, 0, "", "attribute " + name + " of " + object + " is not a fixed-length string");
  const std::size_t len = H5Tget_size(type);
  if (len == 0 || len > (std::size_t{64} << 20)) throw InputError(path, 0, "", "attribute " + name + " has an implausible size");
  std::string out(len, '\0');
  h5read_check(H5Aread(attr, type, out.data()), path, "attribute " + name);
  out.resize(std::min(out.size(), out.find('\0')));
  return out;
}
}  // namespace

std::optional<std::string> H5Reader::attribute_if(const std::string& object, const std::string& name) const {
  if (!has(object)) return std::nullopt;
  return with_attribute(file_, path_, object, name,
                        [&](hid_t attr, hid_t type, hid_t space) { return string_attribute(attr, type, space, path_, object, name); });
}

std::optional<std::string> H5Reader::attribute_text_if(const std::string& object, const std::string& name) const {
  if (!has(object)) return std::nullopt;
  return with_attribute(file_, path_, object, name, [&](hid_t attr, hid_t type, hid_t space) {
    const H5T_class_t cls = H5Tget_class(type);
    if (!((cls == H5T_INTEGER || cls == H5T_FLOAT) && H5Sget_simple_extent_npoints(space) == 1))
      return string_attribute(attr, type, space, path_, object, name);
    char b[40];
    if (cls == H5T_INTEGER) {
      long long v = 0;
      h5read_check(H5Aread(attr, H5T_NATIVE_LLONG, &v), path_, "attribute " + name);
      std::snprintf(b, sizeof b, "%lld", v);
    } else {
      double v = 0;
      h5read_check(H5Aread(attr, H5T_NATIVE_DOUBLE, &v), path_, "attribute " + name);
      std::snprintf(b, sizeof b, "%.17g", v);
    }
    return std::string(b);
  });
}

std::string H5Reader::attribute(const std::string& object, const std::string& name) const {
  auto v = attribute_if(object, name);
  if (!v) throw InputError(path_, 0, "", "no attribute '" + name + "' on " + object);
  return *v;
}

std::vector<std::string> H5Reader::list(const std::string& group) const {
  std::vector<std::string> names;
  if (!has(group)) return names;
  const Handle g(H5Gopen2(file_, group.c_str(), H5P_DEFAULT), H5Gclose);
  if (g.id < 0) return H5Eclear2(H5E_DEFAULT), names;
  H5G_info_t info;
  h5read_check(H5Gget_info(g.id, &info), path_, group);
  for (hsize_t i = 0; i < info.nlinks && i < 100000; ++i) {
    char buf[512];
    const ssize_t len = H5Lget_name_by_idx(g.id, ".", H5_INDEX_NAME, H5_ITER_INC, i, buf, sizeof buf, H5P_DEFAULT);
    if (len > 0) names.emplace_back(buf, static_cast<std::size_t>(std::min<ssize_t>(len, 511)));
  }
  return names;
}

std::vector<double> h5_read_dataset(const std::string& file, const std::string& path) { return H5Reader(file).doubles(path); }
std::vector<std::int64_t> h5_read_int_dataset(const std::string& file, const std::string& path) { return H5Reader(file).ints(path); }
std::vector<std::string> h5_read_string_dataset(const std::string& file, const std::string& path) { return H5Reader(file).strings(path); }
std::vector<std::string> h5_list(const std::string& file, const std::string& group) { return H5Reader(file).list(group); }
std::string h5_read_string_attribute(const std::string& file, const std::string& object, const std::string& name) {
  return H5Reader(file).attribute(object, name);
}
bool h5_has_object(const std::string& file, const std::string& path) {
  try {
    return H5Reader(file).has(path);
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace ftcmc::io
