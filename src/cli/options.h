#pragma once
// Option parsing shared by the subcommands: Boost.Program_options behind one parse(), and numbers
// read as text and checked here (Boost would take "nan", "inf" and 1e308 as they are).
#include <boost/program_options.hpp>
#include <optional>
#include <string>
#include <vector>

#include "io/paths.h"
#include "model/aircraft_file.h"

namespace ftcmc::cli {

namespace po = boost::program_options;

constexpr int kExitOk = 0;
constexpr int kExitMismatch = 1;  // replay: a metric differs from the campaign's row
constexpr int kExitUsage = 2;     // bad input, no trim: nothing written
constexpr int kExitDiverged = 3;  // simulation went non-finite; output up to that time is written
constexpr int kExitIo = 4;        // an output could not be written (disk full); completed work kept
constexpr int kExitInterrupted = 130;

struct Parsed {
  po::variables_map vm;
  bool help = false;
};

/// Parses a subcommand's options (adds --help and prints the help if asked).
Parsed parse(const std::string& cmd, const std::vector<std::string>& args, po::options_description& desc,
             const po::positional_options_description* pos = nullptr);

/// A numeric option as text, with its default shown in the help.
po::typed_value<std::string>* number_value(const char* fallback = nullptr);

/// --key as a finite number in [lo, hi]; nullopt if absent (and no default).
std::optional<double> number_option(const po::variables_map& vm, const std::string& key, double lo, double hi);
double required_number(const po::variables_map& vm, const std::string& key, double lo, double hi);
/// --key as a whole number in [lo, hi].
std::optional<long long> integer_option(const po::variables_map& vm, const std::string& key, long long lo, long long hi);
std::string required_string(const po::variables_map& vm, const std::string& key);

/// "a,b,c" as n finite numbers.
std::vector<double> parse_list(const std::string& text, std::size_t n, const std::string& option);

void add_aircraft_options(po::options_description& d);
io::Overrides sets_of(const po::variables_map& vm);
model::AircraftParams aircraft_from(const po::variables_map& vm);
std::string overrides_text(const po::variables_map& vm);
std::string read_text(const std::string& path);
std::string command_line(const std::string& cmd, const std::vector<std::string>& args);

/// An output option claimed before any work (io::OutputClaim): a regular file or absent, not one of
/// the inputs, not written by another process (its lock, held while the claim lives), and refused if
/// it exists without --force.
[[nodiscard]] io::OutputClaim check_output(const std::string& out, bool force, const std::vector<std::string>& inputs);

}  // namespace ftcmc::cli
