// campaign, summary, replay and bench.
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "store/merge.h"
#include "post/replay.h"
#include "post/query.h"
#include "post/summary_text.h"
#include "post/sensitivity.h"
#include "run/shard.h"
#include "run/runner.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "control/controller.h"
#include "campaign/campaign_file.h"
#include "campaign/validity.h"
#include "store/output.h"
#include "sim/run_output.h"
#include "perf/bench.h"
#include "sim/metrics.h"
#include "util/error.h"
#include "util/utc_time.h"
#include "util/vmath.h"
#include "version.h"

namespace ftcmc::cli {

int cmd_campaign(const std::vector<std::string>& args) {
  po::options_description d("campaign options");
  d.add_options()("campaign", po::value<std::string>(), "campaign file (or a shipped name: smoke, paper_robustness, ...)")(
      "out", po::value<std::string>(), "HDF5 output file (required)")(
      "threads", number_value("0"), "worker threads (0 = number of cores)")(
      "simd", po::value<std::string>()->default_value("auto"),
      "SIMD lanes the plants fly in: auto (the widest this CPU runs), avx512 (8), avx2 (4) or scalar; the results are the same bits")(
      "runs", number_value(), "override campaign.runs")("seed", number_value(), "override campaign.seed")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key: campaign.*, dispersions.*, failure.*, output.* of the campaign, or any scenario key (repeatable)")(
      "shard", po::value<std::string>(),
      "fly one shard: I/N (runs [floor(I R/N), floor((I+1) R/N))), auto (index and count from Slurm, MPI or "
      "FTCMC_SHARD_INDEX/COUNT), or auto/N (count N; index from Slurm, MPI, AWS Batch, Kubernetes); --out may hold {shard}")(
      "resume", "continue an interrupted campaign from its journal")("force", "overwrite an existing output")(
      "quiet", "no progress and no summary");
  po::positional_options_description pos;
  pos.add("campaign", 1);
  const Parsed p = parse("campaign", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  if (!vm.count("campaign")) throw InputError("", 0, "campaign", "give the campaign file");
  if (!vm.count("out")) throw InputError("", 0, "--out", "required option missing");
  if (vm.count("resume") && vm.count("force")) throw InputError("", 0, "--resume", "--resume and --force exclude each other");
  campaign::CampaignOverrides ov;
  ov.sets = sets_of(vm);
  if (const auto r = integer_option(vm, "runs", 1, campaign::kMaxRuns)) ov.runs = static_cast<long>(*r);
  if (const auto s = integer_option(vm, "seed", 0, std::numeric_limits<long long>::max())) ov.seed = *s;
  const int threads = static_cast<int>(*integer_option(vm, "threads", 0, 1024));
  model::SourceCache cache;
  const campaign::CampaignSpec c = campaign::load_campaign(vm["campaign"].as<std::string>(), ov, &cache);
  campaign::RunnerOptions o;
  o.threads = threads;
  o.simd = model::parse_simd_isa(vm["simd"].as<std::string>());
  o.out = vm["out"].as<std::string>();
  o.command = command_line("campaign", args);
  if (vm.count("shard")) {
    const campaign::ShardChoice s = campaign::parse_shard(vm["shard"].as<std::string>(), [](const char* n) { return std::getenv(n); });
    o.range = campaign::shard_range(c.runs, s);
    o.out = campaign::shard_path(o.out, s);
    if (!vm.count("quiet"))
      std::fprintf(stderr, "ftcmc campaign: shard %d of %d (from %s): runs %ld..%ld -> %s\n", s.index, s.count, s.source.c_str(),
                   o.range.begin, o.range.end - 1, o.out.c_str());
  } else if (o.out.find("{shard}") != std::string::npos) {
    throw InputError("", 0, "--out", "holds {shard} but no --shard is given");
  }
  o.resume = vm.count("resume") > 0;
  o.force = vm.count("force") > 0;
  o.quiet = vm.count("quiet") > 0;
  // Draws past a model's data range: flown (the user may mean it), said here and in the file.
  const bool whole = o.range.end <= o.range.begin;
  const campaign::ValidityReport validity = campaign::check_validity(c, whole ? 0 : o.range.begin, whole ? c.runs : o.range.end);
  if (validity.any()) {
    std::string text = validity.text();
    for (std::size_t at = 0, nl; (nl = text.find('\n', at)) != std::string::npos; at = nl + 1)
      std::fprintf(stderr, "ftcmc campaign: warning: %s\n", text.substr(at, nl - at).c_str());
    std::fprintf(stderr, "ftcmc campaign: warning: the rows are marked in /runs/beyond_validity: ftcmc summary OUT --by beyond_validity\n");
  }
  const campaign::RunnerReport r = campaign::run_campaign(c, o);
  if (r.interrupted && !r.complete) {
    std::fprintf(stderr, "ftcmc campaign: interrupted; %s holds the %ld completed simulations; continue with --resume\n", o.out.c_str(), r.records);
    return kExitInterrupted;
  }
  if (!o.quiet && !r.already_complete) {
    std::fprintf(stderr, "ftcmc campaign: %ld simulations in %.1f s (%.1f sims/s) -> %s\n", r.simulations_done, r.wall_s,
                 r.simulations_done / std::max(r.wall_s, 1e-9), o.out.c_str());
    std::cout << campaign::format_summary(campaign::read_summary(o.out), false);
  }
  return kExitOk;
}

int cmd_merge(const std::vector<std::string>& args) {
  po::options_description d("merge options");
  d.add_options()("files", po::value<std::vector<std::string>>()->composing(), "shard files, or folders of them")(
      "out", po::value<std::string>(), "HDF5 output (required)")("force", "overwrite --out")("quiet", "no summary");
  po::positional_options_description pos;
  pos.add("files", -1);
  const Parsed p = parse("merge", args, d, &pos);
  if (p.help) return kExitOk;
  campaign::MergeOptions o;
  o.out = required_string(p.vm, "out");
  if (p.vm.count("files")) o.inputs = p.vm["files"].as<std::vector<std::string>>();
  o.force = p.vm.count("force") > 0;
  o.command = command_line("merge", args);
  const campaign::MergeReport r = campaign::merge_shards(o);
  if (!p.vm.count("quiet")) {
    std::fprintf(stderr, "ftcmc merge: %d files, %ld rows (%ld runs) -> %s\n", r.files, r.rows, r.runs, o.out.c_str());
    std::cout << campaign::format_summary(campaign::read_summary(o.out), false);
  }
  return kExitOk;
}

int cmd_sensitivity(const std::vector<std::string>& args) {
  po::options_description d("sensitivity options");
  d.add_options()("file", po::value<std::string>(), "campaign output (HDF5)")(
      "margin", po::value<std::string>(), "the margin to explain: safety_margin (default) or margin_<criterion>")(
      "metric", po::value<std::string>(), "or any /runs metric, or failure (the 0/1 indicator)")(
      "variant", po::value<std::string>(), "one variant (default: every variant)")(
      "method", po::value<std::string>()->default_value("auto"), "auto (sobol for a saltelli design, else hsic), sobol, hsic")(
      "bootstrap", number_value("1000"), "Sobol': bootstrap resamples of the base points (0: no intervals, else >= 100)")(
      "permutations", number_value("500"), "HSIC: permutations for the p-values (0: no p-values, else >= 99)")(
      "seed", number_value(), "seed of the resampling streams (default: the campaign's)")(
      "no-write", "print only; do not store the result in the file's /sensitivity group")("json", "print JSON");
  po::positional_options_description pos;
  pos.add("file", 1);
  const Parsed p = parse("sensitivity", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  const std::string file = required_string(vm, "file");
  campaign::SensitivityOptions o;
  if (vm.count("margin") && vm.count("metric")) throw InputError("", 0, "--margin", "give --margin or --metric, not both");
  if (vm.count("margin")) {
    o.metric = vm["margin"].as<std::string>();
    o.metric_option = "--margin";
    if (o.metric != "safety_margin" && o.metric.rfind("margin_", 0) != 0)
      throw InputError("", 0, "--margin", "'" + escaped_excerpt(o.metric) + "' is not a margin (safety_margin, margin_<criterion>); use --metric for others");
  }
  if (vm.count("metric")) o.metric = vm["metric"].as<std::string>();
  if (vm.count("variant")) o.variant = vm["variant"].as<std::string>();
  o.method = vm["method"].as<std::string>();
  o.bootstrap = static_cast<int>(*integer_option(vm, "bootstrap", 0, 100000));
  o.permutations = static_cast<int>(*integer_option(vm, "permutations", 0, 100000));
  if (const auto s = integer_option(vm, "seed", 0, std::numeric_limits<long long>::max())) o.seed = static_cast<std::uint64_t>(*s);
  const campaign::SensitivityResult r = campaign::compute_sensitivity(file, o);
  if (!vm.count("no-write")) campaign::write_sensitivity(r);
  std::cout << campaign::format_sensitivity(r, vm.count("json") > 0);
  return kExitOk;
}

int cmd_bench(const std::vector<std::string>& args) {
  po::options_description d("bench options");
  d.add_options()("variant", po::value<std::string>()->default_value("ndi_rbf_ndo"), "the control law (ftcmc controllers lists them)")(
      "threads", number_value("0"), "campaign threads (0 = number of cores)")(
      "runs", number_value("200"), "runs of paper_robustness, flying only --variant, for the campaign figure")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a scenario key of both, e.g. --set fmu.path=law.fmu for --variant fmu (repeatable)")("json", "print JSON");
  const Parsed p = parse("bench", args, d);
  if (p.help) return kExitOk;
  perf::BenchOptions o;
  o.threads = static_cast<int>(*integer_option(p.vm, "threads", 0, 1024));
  o.campaign_runs = static_cast<long>(*integer_option(p.vm, "runs", 1, 1000000));
  o.variant = p.vm["variant"].as<std::string>();
  o.sets = sets_of(p.vm);
  if (!control::controller_registry().find(o.variant))
    throw InputError("", 0, "--variant", "'" + escaped_excerpt(o.variant) + "' is not a registered controller (" + control::controller_registry().names() + ")");
  std::cout << perf::format_bench(perf::run_bench(o), p.vm.count("json") > 0);
  return kExitOk;
}

int cmd_summary(const std::vector<std::string>& args) {
  po::options_description d("summary options");
  d.add_options()("file", po::value<std::vector<std::string>>(), "campaign output (HDF5); several: replicates of one campaign "
                                                                 "flown with different seeds, pooled")(
      "where", po::value<std::string>(), "only the rows where EXPR holds, e.g. 'icing.eta_final <= 0.2 and failed'")(
      "by", po::value<std::vector<std::string>>(),
      "a summary per group: KEY (its values), EXPR:N (N equal bins) or EXPR:a,b,c (bins between edges); repeated: per combination")(
      "quantiles", po::value<std::string>(), "quantile levels in %, e.g. 1,5,10,50,90 (default 50,90,99)")("json", "print JSON");
  po::positional_options_description pos;
  pos.add("file", -1);
  const Parsed p = parse("summary", args, d, &pos);
  if (p.help) return kExitOk;
  if (!p.vm.count("file")) throw InputError("", 0, "file", "give the campaign output file");
  const auto files = p.vm["file"].as<std::vector<std::string>>();
  const bool json = p.vm.count("json") > 0;
  campaign::SummaryQuery q;
  q.files = files;
  if (p.vm.count("where")) q.where = p.vm["where"].as<std::string>();
  if (p.vm.count("by")) q.by = p.vm["by"].as<std::vector<std::string>>();
  if (p.vm.count("quantiles")) {
    const std::string text = p.vm["quantiles"].as<std::string>();
    for (const auto& item : io::split_list(text)) {
      const auto v = io::parse_number(item);
      if (!v || !(*v > 0 && *v < 100)) throw InputError("", 0, "--quantiles", "'" + item + "' in '" + text + "' is not a level in (0, 100) %");
      q.levels.push_back(*v / 100);
    }
    if (q.levels.empty()) throw InputError("", 0, "--quantiles", "give at least one level");
  }
  // One file and no question: the file's own summary (its kind, a search's result).
  if (files.size() == 1 && q.where.empty() && q.by.empty() && q.levels.empty()) {
    std::cout << campaign::format_summary(campaign::read_summary(files.front()), json);
    if (!json) std::cout << campaign::format_mode_tables(files.front());
  } else {
    std::cout << campaign::format_query(campaign::query_summary(q), json);
  }
  return kExitOk;
}

int cmd_runs(const std::vector<std::string>& args) {
  po::options_description d("runs options");
  d.add_options()("file", po::value<std::vector<std::string>>(), "campaign output (HDF5); several: replicates, pooled")(
      "where", po::value<std::string>(), "only the rows where EXPR holds (the expressions of summary --where)")(
      "discordant", po::value<std::string>(), "A,B: the runs where exactly one of the two variants fails (both rows listed)")(
      "columns", po::value<std::string>(), "the columns to list, comma-separated (default: run, variant, status, t_fail, "
                                          "safety_margin, the dispersed keys, reason)")(
      "limit", number_value(), "list at most N rows (the count of all matches is printed to stderr)")("csv", "print CSV")("json", "print JSON");
  po::positional_options_description pos;
  pos.add("file", -1);
  const Parsed p = parse("runs", args, d, &pos);
  if (p.help) return kExitOk;
  if (!p.vm.count("file")) throw InputError("", 0, "file", "give the campaign output file");
  campaign::RunsQuery q;
  q.files = p.vm["file"].as<std::vector<std::string>>();
  if (p.vm.count("where")) q.where = p.vm["where"].as<std::string>();
  if (p.vm.count("discordant")) q.discordant = io::split_list(p.vm["discordant"].as<std::string>());
  if (p.vm.count("columns")) {
    q.columns = io::split_list(p.vm["columns"].as<std::string>());
    for (const auto& c : q.columns)
      if (c.empty()) throw InputError("", 0, "--columns", "an empty column name in '" + p.vm["columns"].as<std::string>() + "'");
  }
  if (p.vm.count("csv") && p.vm.count("json")) throw InputError("", 0, "--csv", "give --csv or --json, not both");
  q.format = p.vm.count("csv") ? campaign::RunsQuery::Format::Csv : p.vm.count("json") ? campaign::RunsQuery::Format::Json
                                                                                        : campaign::RunsQuery::Format::Table;
  if (const auto n = integer_option(p.vm, "limit", 0, campaign::kMaxRuns)) q.limit = static_cast<long>(*n);
  long matched = 0;
  std::cout << campaign::list_runs(q, &matched);
  if (q.format == campaign::RunsQuery::Format::Table || (q.limit >= 0 && matched > q.limit))
    std::cerr << matched << " row" << (matched == 1 ? "" : "s") << " matched" << (q.limit >= 0 && matched > q.limit ? ", " + std::to_string(q.limit) + " listed" : "") << "\n";
  return kExitOk;
}

int cmd_replay(const std::vector<std::string>& args) {
  po::options_description d("replay options");
  d.add_options()("file", po::value<std::string>(), "campaign output (HDF5)")("run", number_value(), "run index K (required)")(
      "variant", po::value<std::string>(), "variant name (default: the campaign's first)")(
      "out", po::value<std::string>(), "HDF5 output of the replayed run (required)")("force", "overwrite --out");
  po::positional_options_description pos;
  pos.add("file", 1);
  const Parsed p = parse("replay", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  const std::string f = required_string(vm, "file"), out = required_string(vm, "out");
  const auto run = integer_option(vm, "run", 0, campaign::kMaxRuns - 1);
  if (!run) throw InputError("", 0, "--run", "required option missing");
  const long k = static_cast<long>(*run);
  const io::OutputClaim claim = check_output(out, vm.count("force") > 0, {f});
  const std::optional<std::string> variant = vm.count("variant") ? std::optional<std::string>(vm["variant"].as<std::string>()) : std::nullopt;
  const campaign::ReplayResult rr = campaign::replay_run(f, k, variant);
  if (rr.full.series.size() > 0) {
    const sim::RunMetrics m = sim::compute_metrics(rr.full.series, rr.scenario);
    std::map<std::string, std::string> attrs = {
        {"format_version", "1"}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT}, {"math", vm::kMathName}, {"created", utc_now()},
        {"command", command_line("replay", args)}, {"scenario", f + " run " + std::to_string(k)},
        {"scenario_text", rr.scenario_text}, {"aircraft", rr.scenario.aircraft.name}, {"aircraft_file", rr.aircraft_text},
        {"kprime_text", rr.kprime_text}, {"variant", rr.variant},
        {"status", sim::status_name(rr.full.status)}, {"reason", rr.full.reason}, {"run", std::to_string(k)}};
    for (const auto& [key, v] : sim::law_provenance(rr.scenario)) attrs[key] = v;
    sim::write_run_h5(out, rr.full, m, attrs);
  }
  for (const auto& diff : rr.differences) std::fprintf(stderr, "ftcmc replay: %s differs: %s\n", rr.variant.c_str(), diff.c_str());
  if (!rr.differences.empty() && rr.file_math != vm::kMathName)
    std::fprintf(stderr,
                 "ftcmc replay: note: the file was written with other transcendental functions (%s) than this build's (%s), "
                 "so its last bits differ (bench/README.md, 'Vector math')\n",
                 rr.file_math.empty() ? "libm" : rr.file_math.c_str(), vm::kMathName);
  std::printf("replayed run %ld, variant %s: %s%s%s; inputs and metrics %s the campaign's row\n", k, rr.variant.c_str(),
              sim::status_name(static_cast<sim::RunStatus>(rr.record.status)), rr.record.reason.empty() ? "" : " - ",
              rr.record.reason.c_str(), rr.differences.empty() ? "bit-identical to" : "DIFFER from");
  return !rr.differences.empty() ? kExitMismatch : kExitOk;
}

}  // namespace ftcmc::cli
