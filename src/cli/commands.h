#pragma once
// The ftcmc subcommands: each parses its own options and calls the library. They return the exit
// code; errors are thrown and mapped by run_cli.
#include <string>
#include <vector>

namespace ftcmc::cli {

int run_cli(const std::vector<std::string>& args);

int cmd_trim(const std::vector<std::string>& args);
int cmd_eval(const std::vector<std::string>& args);
int cmd_simulate(const std::vector<std::string>& args);
int cmd_campaign(const std::vector<std::string>& args);
int cmd_summary(const std::vector<std::string>& args);
int cmd_runs(const std::vector<std::string>& args);
int cmd_replay(const std::vector<std::string>& args);
int cmd_merge(const std::vector<std::string>& args);
int cmd_sensitivity(const std::vector<std::string>& args);
int cmd_falsify(const std::vector<std::string>& args);
int cmd_rare(const std::vector<std::string>& args);
int cmd_bench(const std::vector<std::string>& args);
int cmd_controllers(const std::vector<std::string>& args);
int cmd_keys(const std::vector<std::string>& args);

}  // namespace ftcmc::cli
