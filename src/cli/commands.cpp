#include "cli/commands.h"

#include <iostream>
#include <new>

#include "cli/options.h"
#include "io/paths.h"
#include "util/error.h"
#include "version.h"

namespace ftcmc::cli {

namespace {

const char* kUsage =
    "ftcmc " FTCMC_VERSION " - Monte Carlo robustness analysis of fault-tolerant flight control\n\n"
    "usage: ftcmc <command> [options]\n\n"
    "commands:\n"
    "  trim      trim the aircraft (wings level, climbing, or in a coordinated turn)\n"
    "  eval      forces, moments, air data and state derivatives at one state\n"
    "  simulate  ftcmc simulate SCENARIO.ini --out RUN.h5: the closed loop of a scenario file;\n"
    "            ftcmc simulate --inputs TABLE.csv ...: open loop from a table of controls\n"
    "  campaign  ftcmc campaign FILE.ini --out OUT.h5: a Monte Carlo campaign (parallel, resumable)\n"
    "  summary   ftcmc summary OUT.h5: failure rates with intervals, quantiles, paired comparisons\n"
    "            (--where EXPR, --by KEY|EXPR:BINS, --quantiles; several files: replicates pooled)\n"
    "  runs      ftcmc runs OUT.h5 --where EXPR [--discordant A,B] [--csv|--json]: list rows\n"
    "  replay    ftcmc replay OUT.h5 --run K --out RUN.h5: one campaign run again, with its history\n"
    "  merge     ftcmc merge --out OUT.h5 SHARD.h5 ...: shards of a campaign (--shard) into one file\n"
    "  sensitivity  ftcmc sensitivity OUT.h5: which dispersed keys drive a margin (Sobol', HSIC)\n"
    "  falsify   ftcmc falsify FILE.ini --variant V --budget N --out OUT.h5: the worst case in the box\n"
    "  rare      ftcmc rare FILE.ini --variant V --out OUT.h5: a small failure probability (cross-entropy IS; subset simulation; IS around a falsification's failures)\n"
    "  bench     controller throughput: the law's ns and allocations per update, the plant's, the\n"
    "            closed-loop step, real-time factor, campaign sims/s (--variant NAME)\n"
    "  controllers  the registered control laws (names for controller.variant and campaign.variants)\n"
    "  keys      every scenario key (its own, the aircraft's, the laws'): units, structural or\n"
    "            parametric, and whether a campaign may disperse it\n\n"
    "ftcmc <command> --help shows the options of a command; ftcmc --version the version.\n"
    "exit codes: 0 ok, 1 replay differs, 2 bad input (nothing written), 3 simulation diverged,\n"
    "            4 an output could not be written (completed runs kept), 130 interrupted.\n";

}  // namespace

int run_cli(const std::vector<std::string>& args) {
  io::install_cleanup_on_signals();  // no temporary file outlives a SIGINT, SIGTERM or SIGHUP
  try {
    if (args.empty()) {
      std::cerr << kUsage;
      return kExitUsage;
    }
    const std::string cmd = args[0];
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return kExitOk;
    }
    if (cmd == "--version") {
      std::cout << "ftcmc " << FTCMC_VERSION << " (" << FTCMC_GIT_COMMIT << ")\n";
      return kExitOk;
    }
    if (cmd == "trim") return cmd_trim(rest);
    if (cmd == "eval") return cmd_eval(rest);
    if (cmd == "simulate") return cmd_simulate(rest);
    if (cmd == "campaign") return cmd_campaign(rest);
    if (cmd == "summary") return cmd_summary(rest);
    if (cmd == "runs") return cmd_runs(rest);
    if (cmd == "replay") return cmd_replay(rest);
    if (cmd == "merge") return cmd_merge(rest);
    if (cmd == "sensitivity") return cmd_sensitivity(rest);
    if (cmd == "falsify") return cmd_falsify(rest);
    if (cmd == "rare") return cmd_rare(rest);
    if (cmd == "bench") return cmd_bench(rest);
    if (cmd == "controllers") return cmd_controllers(rest);
    if (cmd == "keys") return cmd_keys(rest);
    std::cerr << "ftcmc: unknown command '" << escaped_excerpt(cmd) << "'\n\n" << kUsage;
    return kExitUsage;
  } catch (const InputError& e) {
    std::cerr << "ftcmc: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const SolveError& e) {
    std::cerr << "ftcmc: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const IoError& e) {
    std::cerr << "ftcmc: error: " << e.what() << "\n";
    return kExitIo;
  } catch (const std::bad_alloc&) {
    std::cerr << "ftcmc: error: out of memory\n";
    return kExitIo;
  } catch (const std::exception& e) {
    std::cerr << "ftcmc: internal error: " << e.what() << "\n";
    return kExitUsage;
  }
}

}  // namespace ftcmc::cli
