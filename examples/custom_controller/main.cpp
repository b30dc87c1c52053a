// The ftcmc command line with one more control law: every command (simulate, campaign, merge,
// sensitivity, falsify, rare, bench, ...) knows "pd" as a variant name.
#include <string>
#include <vector>

#include "cli/commands.h"
#include "pd_law.h"

int main(int argc, char** argv) {
  pd_example::register_pd_law();
  return ftcmc::cli::run_cli(std::vector<std::string>(argv + 1, argv + argc));
}
