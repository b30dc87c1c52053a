#pragma once
// The one adapter that sees HDF5. Files are written to a temporary name and renamed on commit(), so a
// reader never sees a partial file and a failed run leaves none.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ftcmc::io {

class CleanupOnSignal;

class H5Writer {
 public:
  /// Creates "<path>.tmp-<pid>"; the final name appears only at commit().
  explicit H5Writer(const std::string& path);
  /// Edits an existing file the same way: a copy "<path>.tmp-<pid>" is changed, and renamed over
  /// the original at commit(); a failure or a kill leaves the original as it was. `path` must be
  /// the file itself (edit_target() in io/paths.h), not a link to it.
  struct Edit {};
  H5Writer(const std::string& path, Edit);
  ~H5Writer();  // an uncommitted file is removed
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;

  /// Creates group "/a/b" (and parents) if missing.
  void group(const std::string& path);
  /// Removes an object (a group with all it holds) if it exists.
  void remove(const std::string& path);
  /// 1-D float64 dataset with CF-style "units" and "long_name" attributes; chunked + shuffle + deflate.
  void dataset(const std::string& path, const std::vector<double>& data, const std::string& units,
               const std::string& long_name);
  /// 1-D int64 dataset.
  void dataset_int(const std::string& path, const std::vector<std::int64_t>& data, const std::string& units,
                   const std::string& long_name);
  /// 1-D fixed-length string dataset (each string padded to the longest).
  void dataset_strings(const std::string& path, const std::vector<std::string>& data, const std::string& long_name);
  /// 2-D float64 dataset, row-major rows x cols.
  void dataset_2d(const std::string& path, const std::vector<double>& data, std::size_t rows, std::size_t cols,
                  const std::string& units, const std::string& long_name);

  /// An extendible 1-D column, written in blocks (memory stays flat in the row count).
  class Column {
   public:
    Column() = default;
    void append(const double* v, std::size_t n);
    void append_int(const std::int64_t* v, std::size_t n);
    void append_strings(const std::vector<std::string>& v);
    void close();
    ~Column() { close(); }
    Column(Column&& o) noexcept { *this = std::move(o); }
    Column& operator=(Column&& o) noexcept {
      std::swap(ds_, o.ds_);
      std::swap(type_, o.type_);
      std::swap(n_, o.n_);
      std::swap(strlen_, o.strlen_);
      return *this;
    }

   private:
    friend class H5Writer;
    std::int64_t ds_ = -1, type_ = -1;
    unsigned long long n_ = 0;
    std::size_t strlen_ = 0;
  };
  enum class ColumnType { Float64, Int64, String };
  /// Creates an empty extendible column (chunked, shuffle + deflate); strlen for strings.
  Column column(const std::string& path, ColumnType type, const std::string& units, const std::string& long_name,
                std::size_t strlen = 0);

  /// An extendible 2-D float32 table [rows x cols] for time histories, one row per append.
  class Table {
   public:
    Table() = default;
    void append_row(const float* v) { append_rows(v, 1); }
    /// Appends `rows` rows at once (row-major), one extend and one write.
    void append_rows(const float* v, std::size_t rows);
    /// Appends one row given as its encoded chunk (a table of one-row chunks; see io/chunk_codec.h),
    /// written as it is: no filter runs here.
    void append_encoded_row(const std::vector<char>& chunk);
    void close();
    ~Table() { close(); }
    Table(Table&& o) noexcept { *this = std::move(o); }
    Table& operator=(Table&& o) noexcept {
      std::swap(ds_, o.ds_);
      std::swap(cols_, o.cols_);
      std::swap(n_, o.n_);
      std::swap(cap_, o.cap_);
      return *this;
    }

   private:
    friend class H5Writer;
    std::int64_t ds_ = -1;
    unsigned long long cols_ = 0, n_ = 0, cap_ = 0;
  };
  /// chunk_rows rows per chunk (a block of histories is written in one call), filtered by `codec`
  /// (io/chunk_codec.h: kSzip, or shuffle + deflate at a level 0..9).
  Table table(const std::string& path, std::size_t cols, const std::string& units, const std::string& long_name,
              int codec, std::size_t chunk_rows = 1);

  /// String attribute on an object ("/" for the root).
  void attribute(const std::string& object, const std::string& name, const std::string& value);
  void attribute(const std::string& object, const std::string& name, double value);
  void attribute(const std::string& object, const std::string& name, std::int64_t value);
  /// Rows of a 1-D dataset of this (still open) file, and count of its values from offset as float64.
  std::size_t length(const std::string& path);
  void read_block(const std::string& path, std::size_t offset, std::size_t count, double* out);
  /// Closes and renames into place.
  void commit();

 private:
  std::string path_, tmp_;
  std::int64_t file_ = -1;
  std::unique_ptr<CleanupOnSignal> cleanup_;  // the temporary file, removed if a signal ends the process
};

/// A file opened for reading, validated at every step: InputError names the file and the object
/// when it is missing, truncated, not HDF5, or holds an object of another rank, type or size.
class H5Reader {
 public:
  explicit H5Reader(const std::string& path);
  ~H5Reader();
  H5Reader(const H5Reader&) = delete;
  H5Reader& operator=(const H5Reader&) = delete;

  const std::string& path() const { return path_; }
  bool has(const std::string& object) const;
  /// Rows of a 1-D dataset.
  std::size_t length(const std::string& dataset) const;
  /// 1-D numeric dataset as float64 (any numeric class converts).
  std::vector<double> doubles(const std::string& dataset) const;
  /// 1-D integer dataset (a float dataset is refused: no silent truncation).
  std::vector<std::int64_t> ints(const std::string& dataset) const;
  /// count values of a 1-D numeric dataset from row offset.
  void read_doubles(const std::string& dataset, std::size_t offset, std::size_t count, double* out) const;
  /// 1-D fixed-length string dataset; read_strings: count values from row offset.
  std::vector<std::string> strings(const std::string& dataset) const;
  std::vector<std::string> read_strings(const std::string& dataset, std::size_t offset, std::size_t count) const;
  /// A 2-D numeric dataset as float64, row-major, with its shape.
  std::vector<double> doubles_2d(const std::string& dataset, std::size_t& rows, std::size_t& cols) const;
  /// Shape of a 2-D dataset (rows, cols), and one of its rows as float32.
  std::pair<std::size_t, std::size_t> shape2(const std::string& dataset) const;
  void read_row(const std::string& dataset, std::size_t row, std::size_t cols, float* out) const;
  /// True if the 2-D dataset is chunked one row per chunk with the filters of `codec` (SZIP with
  /// io::szip_params, or shuffle then deflate at that level, none at 0): the layout whose chunks
  /// read_encoded_row gives as they are.
  bool has_row_chunks(const std::string& dataset, int codec) const;
  /// The codec of such a dataset (nullopt: another layout or other filters).
  std::optional<int> row_codec(const std::string& dataset) const;
  /// One row's chunk as stored (filtered), checked to be no larger than `max_bytes`.
  void read_encoded_row(const std::string& dataset, std::size_t row, std::size_t max_bytes, std::vector<char>& out) const;
  /// A scalar fixed-length string attribute ("/" for the root); attribute_if: nullopt if absent.
  std::string attribute(const std::string& object, const std::string& name) const;
  std::optional<std::string> attribute_if(const std::string& object, const std::string& name) const;
  /// A scalar attribute as text: a string as it is, a number as %.17g (a whole int64 in digits).
  std::optional<std::string> attribute_text_if(const std::string& object, const std::string& name) const;
  /// Member names of a group (empty if it does not exist).
  std::vector<std::string> list(const std::string& group) const;

 private:
  std::int64_t open_dataset(const std::string& path, int rank, unsigned long long* dims) const;
  std::string path_;
  std::int64_t file_ = -1;
};

/// Reading back, for tests and tools: a 1-D float64 dataset and a string attribute.
std::vector<double> h5_read_dataset(const std::string& file, const std::string& path);
std::vector<std::int64_t> h5_read_int_dataset(const std::string& file, const std::string& path);
std::vector<std::string> h5_read_string_dataset(const std::string& file, const std::string& path);
/// Names of the members of a group.
std::vector<std::string> h5_list(const std::string& file, const std::string& group);
std::string h5_read_string_attribute(const std::string& file, const std::string& object, const std::string& name);
bool h5_has_object(const std::string& file, const std::string& path);

}  // namespace ftcmc::io
