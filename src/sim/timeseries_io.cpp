#include "sim/timeseries_io.h"

#include "io/paths.h"
#include "util/error.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "io/hdf5_file.h"
#include "io/ini.h"
#include "util/error.h"

namespace ftcmc::sim {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {
}  // namespace

sim::InputTable read_input_table(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path, 0, "", "cannot open input table");
  static const char* kHeader[] = {"t", "delta_e", "delta_a", "delta_r", "delta_t"};
  sim::InputTable tab;
  std::string line;
  int n = 0;
  bool header = false;
  while (std::getline(f, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(trim(c));
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (!header) {
      bool ok = cells.size() == 5;
      for (int i = 0; ok && i < 5; ++i) ok = cells[i] == kHeader[i];
      if (!ok) throw InputError(path, n, "", "expected the header 't,delta_e,delta_a,delta_r,delta_t'");
      header = true;
      continue;
    }
    if (cells.size() != 5) throw InputError(path, n, "", "expected 5 columns, got " + std::to_string(cells.size()));
    double v[5];
    for (int i = 0; i < 5; ++i) {
      const auto x = parse_number(cells[i]);
      if (!x) throw InputError(path, n, kHeader[i], "not a number: '" + cells[i] + "'");
      v[i] = *x;
    }
    if (!tab.t_s.empty() && !(v[0] > tab.t_s.back()))
      throw InputError(path, n, "t", "times must increase strictly");
    tab.t_s.push_back(v[0]);
    tab.u.push_back({v[1], v[2], v[3], v[4]});
  }
  if (!header) throw InputError(path, 0, "", "empty input table (no header)");
  if (tab.t_s.empty()) throw InputError(path, 0, "", "input table has no rows");
  return tab;
}

void offset_and_check_input_table(sim::InputTable& table, const model::Controls& base, const std::string& path) {
  for (std::size_t i = 0; i < table.u.size(); ++i) {
    auto& u = table.u[i];
    u.delta_e += base.delta_e;
    u.delta_a += base.delta_a;
    u.delta_r += base.delta_r;
    u.delta_t += base.delta_t;
    if (u.delta_t < 0 || u.delta_t > 1)
      throw InputError(path, 0, "delta_t", "throttle " + std::to_string(u.delta_t) + " at t = " +
                                               std::to_string(table.t_s[i]) + " s is outside [0, 1]");
  }
}

void write_timeseries_h5(const std::string& path, const sim::TimeSeries& ts,
                         const std::map<std::string, std::string>& root_attributes) {
  H5Writer w(path);
  w.group("/timeseries");
  for (std::size_t i = 0; i < ts.channels().size(); ++i) {
    const auto& c = ts.channels()[i];
    w.dataset("/timeseries/" + c.name, ts.column(i), c.units, c.long_name);
  }
  for (const auto& [k, v] : root_attributes) w.attribute("/", k, v);
  w.commit();
}

void write_timeseries_csv(const std::string& path, const sim::TimeSeries& ts) {
  const std::string tmp = temporary_path(path);
  bool ok = true;
  {
    std::ofstream f(tmp);
    if (!f) throw IoError("cannot create '" + tmp + "'" + free_space_note(tmp));
    for (std::size_t i = 0; i < ts.channels().size(); ++i) f << (i ? "," : "") << ts.channels()[i].name;
    f << '\n';
    char buf[32];
    for (std::size_t r = 0; r < ts.size() && f; ++r) {
      for (std::size_t i = 0; i < ts.channels().size(); ++i) {
        std::snprintf(buf, sizeof buf, "%.17g", ts.column(i)[r]);
        f << (i ? "," : "") << buf;
      }
      f << '\n';
    }
    f.close();
    ok = static_cast<bool>(f);
  }
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, path, ec);
  if (!ok || ec) {
    const std::string note = free_space_note(path);
    std::filesystem::remove(tmp, ec);
    throw IoError("cannot write '" + path + "'" + note);
  }
}

}  // namespace ftcmc::sim
