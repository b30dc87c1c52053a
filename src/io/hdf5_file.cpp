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
struct SilenceErrors {
  SilenceErrors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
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

}  // namespace

H5Writer::H5Writer(const std::string& path) : path_(path) {
  tmp_ = path + ".tmp-" + std::to_string(::getpid());
  file_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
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
  const auto slash = path.rfind('/');
  if (slash != std::string::npos && slash > 0) group(path.substr(0, slash));
  const hsize_t n = data.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (n > 0) {
    const hsize_t chunk = std::min<hsize_t>(n, 8192);  // 64 KiB of float64
    H5Pset_chunk(dcpl, 1, &chunk);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 4);
  }
  const hid_t ds = H5Dcreate2(file_, path.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  h5check(ds, "create dataset " + path);
  if (n > 0) h5check(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), "write " + path);
  write_string_attr(ds, "units", units);
  write_string_attr(ds, "long_name", long_name);
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
}

void H5Writer::attribute(const std::string& object, const std::string& name, const std::string& value) {
  const hid_t obj = H5Oopen(file_, object.c_str(), H5P_DEFAULT);
  h5check(obj, "open " + object);
  write_string_attr(obj, name, value);
  H5Oclose(obj);
}

void H5Writer::attribute(const std::string& object, const std::string& name, double value) {
  const hid_t obj = H5Oopen(file_, object.c_str(), H5P_DEFAULT);
  h5check(obj, "open " + object);
  write_scalar_attr(obj, name, H5T_NATIVE_DOUBLE, value);
  H5Oclose(obj);
}

void H5Writer::attribute(const std::string& object, const std::string& name, std::int64_t value) {
  const hid_t obj = H5Oopen(file_, object.c_str(), H5P_DEFAULT);
  h5check(obj, "open " + object);
  write_scalar_attr(obj, name, H5T_NATIVE_INT64, value);
  H5Oclose(obj);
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

std::vector<double> h5_read_dataset(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  h5check(f, "open " + file);
  const hid_t ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (ds < 0) {
    H5Fclose(f);
    throw std::runtime_error("HDF5: no dataset " + path + " in " + file);
  }
  const hid_t space = H5Dget_space(ds);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space, &n, nullptr);
  std::vector<double> out(n);
  if (n > 0) H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(f);
  return out;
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

bool h5_has_object(const std::string& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  const bool ok = H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0;
  H5Fclose(f);
  return ok;
}

}  // namespace ftcmc::io
