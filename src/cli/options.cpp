#include "cli/options.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "io/ini.h"
#include "io/paths.h"
#include "util/error.h"

namespace ftcmc::cli {

Parsed parse(const std::string& cmd, const std::vector<std::string>& args, po::options_description& desc,
             const po::positional_options_description* pos) {
  desc.add_options()("help,h", "show this help");
  Parsed p;
  try {
    po::command_line_parser parser(args);
    parser.options(desc);
    if (pos) parser.positional(*pos);
    po::store(parser.run(), p.vm);
    po::notify(p.vm);
  } catch (const po::error& e) {
    throw InputError("ftcmc " + cmd + ": " + escaped_excerpt(e.what(), 200) + " (see ftcmc " + cmd + " --help)");
  }
  p.help = p.vm.count("help") > 0;
  if (p.help) std::cout << "usage: ftcmc " << cmd << " [options]\n\n" << desc;
  return p;
}

po::typed_value<std::string>* number_value(const char* fallback) {
  auto* v = po::value<std::string>();
  if (fallback) v->default_value(fallback);
  return v;
}

std::optional<double> number_option(const po::variables_map& vm, const std::string& key, double lo, double hi) {
  if (!vm.count(key)) return std::nullopt;
  const std::string& text = vm[key].as<std::string>();
  const auto v = io::parse_number(text);
  if (!v) throw InputError("", 0, "--" + key, "not a finite number: '" + escaped_excerpt(text) + "'");
  if (!(*v >= lo && *v <= hi)) {
    std::ostringstream os;
    os << "must be in [" << lo << ", " << hi << "], got " << *v;
    throw InputError("", 0, "--" + key, os.str());
  }
  return v;
}

double required_number(const po::variables_map& vm, const std::string& key, double lo, double hi) {
  const auto v = number_option(vm, key, lo, hi);
  if (!v) throw InputError("", 0, "--" + key, "required option missing");
  return *v;
}

std::optional<long long> integer_option(const po::variables_map& vm, const std::string& key, long long lo, long long hi) {
  if (!vm.count(key)) return std::nullopt;
  const std::string& text = vm[key].as<std::string>();
  const auto v = io::parse_integer(text);
  if (!v || *v < lo || *v > hi)
    throw InputError("", 0, "--" + key, "must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" +
                                            escaped_excerpt(text) + "'");
  return v;
}

std::string required_string(const po::variables_map& vm, const std::string& key) {
  if (!vm.count(key)) throw InputError("", 0, "--" + key, "required option missing");
  return vm[key].as<std::string>();
}

std::vector<double> parse_list(const std::string& text, std::size_t n, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string c; std::getline(ss, c, ',');) {
    const auto x = io::parse_number(c);
    if (!x) throw InputError("", 0, option, "not a finite number: '" + escaped_excerpt(c) + "'");
    v.push_back(*x);
  }
  if (v.size() != n)
    throw InputError("", 0, option, "expected " + std::to_string(n) + " comma-separated numbers, got " + std::to_string(v.size()));
  return v;
}

void add_aircraft_options(po::options_description& d) {
  d.add_options()("aircraft", po::value<std::string>()->default_value("aerosonde"),
                  "aircraft: shipped name (aerosonde, aerosonde_mavsim) or path to an INI file")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a parameter, e.g. --set aircraft.mass=31.5 (repeatable)");
}

io::Overrides sets_of(const po::variables_map& vm) {
  io::Overrides ov;
  if (vm.count("set"))
    for (const auto& kv : vm["set"].as<std::vector<std::string>>()) ov.push_back(io::split_assignment(kv));
  return ov;
}

model::AircraftParams aircraft_from(const po::variables_map& vm) {
  return model::load_aircraft(vm["aircraft"].as<std::string>(), sets_of(vm));
}

std::string overrides_text(const po::variables_map& vm) {
  std::string s;
  if (vm.count("set"))
    for (const auto& kv : vm["set"].as<std::vector<std::string>>()) s += (s.empty() ? "" : "\n") + kv;
  return s;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string command_line(const std::string& cmd, const std::vector<std::string>& args) {
  std::string s = "ftcmc " + cmd;
  for (const auto& a : args) s += " " + a;
  return s;
}

io::OutputClaim check_output(const std::string& out, bool force, const std::vector<std::string>& inputs) {
  return io::OutputClaim(out, inputs, "--out", force);
}

}  // namespace ftcmc::cli
