#include "io/hdf5_file.h"

#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace ftcmc::io {

namespace {

void h5check(long long rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error("HDF5: " + what + " failed");
}

// HDF5 prints its error stack to stderr by default; failures are reported by exceptions instead.
// Its internal free lists keep every block they ever held (heaptrack: ~10 MB after 12,000
// simulations, growing with the file); bounded lists keep memory flat in the number of runs.
struct SilenceErrors {
  SilenceErrors() {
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

hid_t make_dcpl(hsize_t chunk_rows, hsize_t chunk_cols, int rank, int deflate) {
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  hsize_t chunk[2] = {chunk_rows, chunk_cols};
  H5Pset_chunk(dcpl, rank, chunk);
  H5Pset_shuffle(dcpl);
  if (deflate > 0) H5Pset_deflate(dcpl, static_cast<unsigned>(deflate));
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

H5Writer::H5Writer(const std::string& path) : path_(path) {
  tmp_ = path + ".tmp-" + std::to_string(::getpid());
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
  if (file_ < 0) throw std::runtime_error("cannot create HDF5 file '" + tmp_ + "'");
}

H5Writer::~H5Writer() {
  if (file_ >= 0) {
    H5Fclose(file_);
    std::remove(tmp_.c_str());
  }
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
  const hsize_t newsize[2] = {n_ + rows, cols_};
  h5check(H5Dset_extent(ds_, newsize), "extend table");
  const hid_t fspace = H5Dget_space(ds_);
  const hsize_t start[2] = {n_, 0}, cnt[2] = {rows, cols_};
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, cnt, nullptr);
  const hid_t mspace = H5Screate_simple(2, cnt, nullptr);
  h5check(H5Dwrite(ds_, H5T_NATIVE_FLOAT, mspace, fspace, H5P_DEFAULT, v), "append table rows");
  H5Sclose(mspace);
  H5Sclose(fspace);
  n_ += rows;
}
void H5Writer::Table::close() {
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

std::vector<double> H5Writer::read_column(const std::string& path) {
  H5Fflush(file_, H5F_SCOPE_LOCAL);
  const hid_t ds = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  h5check(ds, "open " + path);
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<double> out(n);
  if (n > 0) h5check(H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + path);
  H5Sclose(space);
  H5Dclose(ds);
  return out;
}

void H5Writer::commit() {
  h5check(H5Fclose(file_), "close " + tmp_);
  file_ = -1;
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot rename '" + tmp_ + "' to '" + path_ + "': " + ec.message());
  }
}

namespace {
// Opens file and dataset, hands them to f, closes both (also when f throws).
template <class F>
auto with_dataset(const std::string& file, const std::string& path, F&& f) {
  const hid_t fh = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  h5check(fh, "open " + file);
  const hid_t ds = H5Dopen2(fh, path.c_str(), H5P_DEFAULT);
  if (ds < 0) {
    H5Fclose(fh);
    throw std::runtime_error("HDF5: no dataset " + path + " in " + file);
  }
  struct Close {
    hid_t f, d;
    ~Close() {
      H5Dclose(d);
      H5Fclose(f);
    }
  } close{fh, ds};
  return f(ds);
}

hsize_t extent(hid_t ds) {
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  H5Sclose(space);
  return n;
}

template <class T>
std::vector<T> read_numeric(const std::string& file, const std::string& path, hid_t memtype) {
  return with_dataset(file, path, [&](hid_t ds) {
    std::vector<T> out(extent(ds));
    if (!out.empty()) h5check(H5Dread(ds, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + path);
    return out;
  });
}
}  // namespace

std::vector<double> h5_read_dataset(const std::string& file, const std::string& path) {
  return read_numeric<double>(file, path, H5T_NATIVE_DOUBLE);
}

std::string h5_read_string_attribute(const std::string& file, const std::string& object, const std::string& name) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  h5check(f, "open " + file);
  const hid_t obj = H5Oopen(f, object.c_str(), H5P_DEFAULT);
  const hid_t attr = obj >= 0 ? H5Aopen(obj, name.c_str(), H5P_DEFAULT) : -1;
  std::string out;
  if (attr >= 0) {
    const hid_t type = H5Aget_type(attr);
    out.resize(H5Tget_size(type));
    H5Aread(attr, type, out.data());
    H5Tclose(type);
    H5Aclose(attr);
    out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
  }
  if (obj >= 0) H5Oclose(obj);
  H5Fclose(f);
  if (attr < 0) throw std::runtime_error("HDF5: no attribute " + name + " on " + object + " in " + file);
  return out;
}

std::vector<std::int64_t> h5_read_int_dataset(const std::string& file, const std::string& path) {
  return read_numeric<std::int64_t>(file, path, H5T_NATIVE_INT64);
}

std::vector<std::string> h5_read_string_dataset(const std::string& file, const std::string& path) {
  return with_dataset(file, path, [&](hid_t ds) {
    const hid_t type = H5Dget_type(ds);
    const std::size_t len = H5Tget_size(type);
    const hsize_t n = extent(ds);
    std::vector<char> buf(len * n);
    if (n > 0) H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    H5Tclose(type);
    std::vector<std::string> out(n);
    for (hsize_t i = 0; i < n; ++i) {
      const std::string v(buf.data() + i * len, len);
      out[i] = v.substr(0, v.find('\0'));
    }
    return out;
  });
}

std::vector<std::string> h5_list(const std::string& file, const std::string& group) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  h5check(f, "open " + file);
  std::vector<std::string> names;
  const hid_t g = H5Gopen2(f, group.c_str(), H5P_DEFAULT);
  if (g >= 0) {
    H5G_info_t info;
    H5Gget_info(g, &info);
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      char buf[512];
      const ssize_t len = H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, buf, sizeof buf, H5P_DEFAULT);
      if (len > 0) names.emplace_back(buf, static_cast<std::size_t>(std::min<ssize_t>(len, 511)));
    }
    H5Gclose(g);
  }
  H5Fclose(f);
  return names;
}

bool h5_has_object(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  const bool ok = H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0;
  H5Fclose(f);
  return ok;
}

}  // namespace ftcmc::io
