#pragma once
// Column store of logged channels; preallocated by the caller so logging does not allocate per sample.
#include <stdexcept>
#include <string>
#include <vector>

namespace ftcmc::sim {

struct Channel {
  std::string name, units, long_name;
};

class TimeSeries {
 public:
  TimeSeries() = default;
  explicit TimeSeries(std::vector<Channel> channels) : channels_(std::move(channels)), data_(channels_.size()) {}
  /// Empties the columns but keeps their memory, so a reused series does not allocate again.
  void clear() {
    for (auto& c : data_) c.clear();
  }
  void reserve(std::size_t n) {
    for (auto& c : data_) c.reserve(n);
  }
  /// One value per channel, in channel order.
  template <class Row>
  void append(const Row& row) {
    for (std::size_t i = 0; i < data_.size(); ++i) data_[i].push_back(row[i]);
  }
  std::size_t size() const { return data_.empty() ? 0 : data_[0].size(); }
  const std::vector<Channel>& channels() const { return channels_; }
  const std::vector<double>& column(std::size_t i) const { return data_[i]; }
  /// Moves the columns out (the series keeps its channels, with empty columns).
  std::vector<std::vector<double>> release_columns() {
    std::vector<std::vector<double>> d(data_.size());
    d.swap(data_);
    return d;
  }
  /// Column by name; throws std::out_of_range if absent.
  const std::vector<double>& column(const std::string& name) const;

 private:
  std::vector<Channel> channels_;
  std::vector<std::vector<double>> data_;
};

inline const std::vector<double>& TimeSeries::column(const std::string& name) const {
  for (std::size_t i = 0; i < channels_.size(); ++i)
    if (channels_[i].name == name) return data_[i];
  throw std::out_of_range("no channel " + name);
}

}  // namespace ftcmc::sim
