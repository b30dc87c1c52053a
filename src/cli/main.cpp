#include <string>
#include <vector>

#include "cli/commands.h"

int main(int argc, char** argv) { return ftcmc::cli::run_cli(std::vector<std::string>(argv + 1, argv + argc)); }
