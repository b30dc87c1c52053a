#pragma once
// The one adapter that sees HDF5. Files are written to a temporary name and renamed on commit(), so a
// reader never sees a partial file and a failed run leaves none.
#include <cstdint>
#include <string>
#include <vector>

namespace ftcmc::io {

class H5Writer {
 public:
  /// Creates "<path>.tmp-<pid>"; the final name appears only at commit().
  explicit H5Writer(const std::string& path);
  ~H5Writer();  // an uncommitted file is removed
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  /// Creates group "/a/b" (and parents) if missing.
  void group(const std::string& path);
  /// 1-D float64 dataset with CF-style "units" and "long_name" attributes; chunked + shuffle + deflate.
  void dataset(const std::string& path, const std::vector<double>& data, const std::string& units,
               const std::string& long_name);
  /// String attribute on an object ("/" for the root).
  void attribute(const std::string& object, const std::string& name, const std::string& value);
  void attribute(const std::string& object, const std::string& name, double value);
  void attribute(const std::string& object, const std::string& name, std::int64_t value);
  /// Closes and renames into place.
  void commit();

 private:
  std::string path_, tmp_;
  std::int64_t file_ = -1;
};

/// Reading back, for tests and tools: a 1-D float64 dataset and a string attribute.
std::vector<double> h5_read_dataset(const std::string& file, const std::string& path);
std::string h5_read_string_attribute(const std::string& file, const std::string& object, const std::string& name);
bool h5_has_object(const std::string& file, const std::string& path);

}  // namespace ftcmc::io
