#pragma once
// Structured edits of an HDF5 file for the fuzz targets of ftcmc's readers: datasets replaced by others
// of any length, type, rank and value, or removed; root attributes rewritten, retyped, removed, or the
// hash made to match edited texts. Raw byte flips would mostly test the HDF5 library's own parser,
// which is not ftcmc's to fix; these edits reach every index, length and enum ftcmc reads.
#include <fuzzer/FuzzedDataProvider.h>
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "util/hash.h"

namespace ftcmc::fuzz {

inline double special(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 9)) {
    case 0: return std::numeric_limits<double>::quiet_NaN();
    case 1: return std::numeric_limits<double>::infinity();
    case 2: return -1;
    case 3: return 1e300;
    case 4: return 0.5;
    case 5: return static_cast<double>(in.ConsumeIntegralInRange(-3, 20));
    case 6: return 9.3e18;
    default: return in.ConsumeFloatingPoint<double>();
  }
}

inline void replace_dataset(hid_t f, const char* path, FuzzedDataProvider& in) {
  if (H5Lexists(f, path, H5P_DEFAULT) > 0) H5Ldelete(f, path, H5P_DEFAULT);
  const int kind = in.ConsumeIntegralInRange(0, 4);
  if (kind == 0) return;  // removed
  const hsize_t n = in.ConsumeIntegralInRange<hsize_t>(0, 40);
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  if (kind == 1 || kind == 2) {  // float64 or int64, 1-D
    std::vector<double> v(n);
    for (auto& x : v) x = special(in);
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t type = kind == 1 ? H5T_IEEE_F64LE : H5T_STD_I64LE;
    const hid_t ds = H5Dcreate2(f, path, type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (ds >= 0 && n > 0) {
      if (kind == 1) H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      else {
        std::vector<long long> iv(n);
        for (hsize_t i = 0; i < n; ++i) iv[i] = std::isfinite(v[i]) && std::abs(v[i]) < 9e18 ? static_cast<long long>(v[i]) : -7;
        H5Dwrite(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, iv.data());
      }
    }
    if (ds >= 0) H5Dclose(ds);
    H5Sclose(space);
  } else if (kind == 3) {  // fixed strings
    const std::size_t len = in.ConsumeIntegralInRange<std::size_t>(1, 16);
    std::string buf = in.ConsumeBytesAsString(len * n);
    buf.resize(len * n, '\0');
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, len);
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t ds = H5Dcreate2(f, path, type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (ds >= 0 && n > 0) H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    if (ds >= 0) H5Dclose(ds);
    H5Sclose(space);
    H5Tclose(type);
  } else {  // 2-D float32
    const hsize_t dims[2] = {n, in.ConsumeIntegralInRange<hsize_t>(0, 30)};
    std::vector<float> v(dims[0] * dims[1], 1.0f);
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t ds = H5Dcreate2(f, path, H5T_IEEE_F32LE, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    if (ds >= 0 && !v.empty()) H5Dwrite(ds, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    if (ds >= 0) H5Dclose(ds);
    H5Sclose(space);
  }
  H5Pclose(lcpl);
}

inline std::string read_attr(hid_t f, const char* name) {
  if (H5Aexists(f, name) <= 0) return "";
  const hid_t a = H5Aopen(f, name, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  std::string s;
  if (H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) <= 0) {
    s.resize(H5Tget_size(t));
    H5Aread(a, t, s.data());
    s.resize(std::min(s.size(), s.find('\0')));
  }
  H5Tclose(t);
  H5Aclose(a);
  return s;
}

inline void write_attr(hid_t f, const char* name, const std::string& v) {
  if (H5Aexists(f, name) > 0) H5Adelete(f, name);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(v.size(), 1));
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  std::string padded = v.empty() ? std::string(1, '\0') : v;
  if (a >= 0) H5Awrite(a, t, padded.data()), H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

inline void edit_attribute(hid_t f, const char* name, FuzzedDataProvider& in) {
  const std::string cur = read_attr(f, name);
  switch (in.ConsumeIntegralInRange(0, 4)) {
    case 0:
      if (H5Aexists(f, name) > 0) H5Adelete(f, name);
      break;
    case 1: write_attr(f, name, in.ConsumeRandomLengthString(64)); break;
    case 2: {  // an edit of the current text: a line changed, cut, or doubled
      std::string s = cur;
      if (!s.empty()) {
        const std::size_t at = in.ConsumeIntegralInRange<std::size_t>(0, s.size() - 1);
        s.replace(at, in.ConsumeIntegralInRange<std::size_t>(0, 8), in.ConsumeRandomLengthString(12));
      }
      write_attr(f, name, s);
      break;
    }
    case 3: {  // a numeric attribute where a string is expected
      if (H5Aexists(f, name) > 0) H5Adelete(f, name);
      const hid_t sp = H5Screate(H5S_SCALAR);
      const hid_t a = H5Acreate2(f, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
      const double v = special(in);
      if (a >= 0) H5Awrite(a, H5T_NATIVE_DOUBLE, &v), H5Aclose(a);
      H5Sclose(sp);
      break;
    }
    default: {  // the hash made to match whatever the stored texts now say
      const std::string t = read_attr(f, "campaign_effective") + "\n--scenario--\n" + read_attr(f, "scenario_text");
      char h[20];
      std::snprintf(h, sizeof h, "%016llx", static_cast<unsigned long long>(ftcmc::fnv1a64(t.data(), t.size())));
      write_attr(f, "hash", h);
    }
  }
}

}  // namespace ftcmc::fuzz
