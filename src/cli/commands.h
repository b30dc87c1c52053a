#pragma once
// The ftcmc subcommands: each parses its own options and calls the library. They return the exit
// code; errors are thrown and mapped by run_cli.
#include <string>
#include <vector>

namespace ftcmc::cli {

int run_cli(const std::vector<std::string>& args);

}  // namespace ftcmc::cli
