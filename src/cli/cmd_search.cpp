// falsify and rare: the searches over a campaign's dispersion box.
#include <cstdio>
#include <iostream>

#include "campaign/campaign_file.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "model/plant_batch.h"
#include "search/falsify.h"
#include "search/rare.h"
#include "util/error.h"

namespace ftcmc::cli {

namespace {
// The campaign, its overrides, and the options falsify and rare share.
void add_common(po::options_description& d) {
  d.add_options()("campaign", po::value<std::string>(), "campaign file (or a shipped name): its dispersions are the box")(
      "variant", po::value<std::string>(), "the controller variant to search (required)")(
      "margin", po::value<std::string>()->default_value("safety_margin"), "the margin to steer by: safety_margin or margin_<criterion>")(
      "seed", number_value("1"), "seed of the search (and of every evaluation's noise)")(
      "threads", number_value("0"), "worker threads (0 = number of cores)")(
      "simd", po::value<std::string>()->default_value("auto"), "SIMD lanes a batch of evaluations flies in: auto, avx512, avx2, scalar (the same bits)")(
      "set", po::value<std::vector<std::string>>()->composing(), "override a key of the campaign or scenario (repeatable)")(
      "out", po::value<std::string>(), "HDF5 output (required)")("resume", "continue an interrupted search from its journal")(
      "force", "overwrite an existing output")("quiet", "no progress bar (the result is still printed)")("json", "print the result as JSON");
}

// The shared options into o; the campaign (the box) loaded with its overrides.
campaign::CampaignSpec read_common(const po::variables_map& vm, const char* cmd, const std::vector<std::string>& args,
                                   search::SearchCommon& o, model::SourceCache& cache) {
  if (!vm.count("campaign")) throw InputError("", 0, "campaign", "give the campaign file");
  if (vm.count("resume") && vm.count("force")) throw InputError("", 0, "--resume", "--resume and --force exclude each other");
  o.variant = required_string(vm, "variant");
  o.out = required_string(vm, "out");
  o.margin = vm["margin"].as<std::string>();
  o.seed = static_cast<std::uint64_t>(*integer_option(vm, "seed", 0, std::numeric_limits<long long>::max()));
  o.threads = static_cast<int>(*integer_option(vm, "threads", 0, 1024));
  o.simd = static_cast<int>(model::parse_simd_isa(vm["simd"].as<std::string>()));
  o.resume = vm.count("resume") > 0;
  o.force = vm.count("force") > 0;
  o.quiet = vm.count("quiet") > 0;
  o.command = command_line(cmd, args);
  campaign::CampaignOverrides ov;
  ov.sets = sets_of(vm);
  return campaign::load_campaign(vm["campaign"].as<std::string>(), ov, &cache);
}

int interrupted(const char* cmd, long simulations, const std::string& out) {
  std::fprintf(stderr, "ftcmc %s: interrupted after %ld simulations; the journal %s.journal keeps them: continue with --resume\n", cmd,
               simulations, out.c_str());
  return kExitInterrupted;
}
}  // namespace

int cmd_falsify(const std::vector<std::string>& args) {
  po::options_description d("falsify options");
  add_common(d);
  d.add_options()("budget", number_value("200"), "simulations at most")(
      "method", po::value<std::string>()->default_value("lhs-sbplx"),
      "lhs-sbplx, lhs-cobyla, lhs-bobyqa, crs2, direct-l, isres, random")(
      "start-points", number_value("auto"), "lhs-*: points of the space-filling start batch (auto: 2 (d + 1), at most budget / 4, at least 2)")(
      "local-budget", number_value("auto"), "lhs-*: simulations per local run before it restarts from the next start (auto: 4 (d + 1))");
  po::positional_options_description pos;
  pos.add("campaign", 1);
  const Parsed p = parse("falsify", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  search::FalsifyOptions o;
  model::SourceCache cache;
  const campaign::CampaignSpec base = read_common(vm, "falsify", args, o, cache);
  try {
    o.method = search::parse_falsify_method(vm["method"].as<std::string>());
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, "--method", e.what());
  }
  o.budget = static_cast<long>(*integer_option(vm, "budget", 1, 1000000));
  // Options of the lhs-* methods: "auto" (0 inside), or a count of at least 1; refused with the
  // methods that have no start batch and no local runs, which would ignore them.
  const bool lhs = vm["method"].as<std::string>().rfind("lhs-", 0) == 0;
  for (const char* k : {"start-points", "local-budget"})
    if (!lhs && !vm[k].defaulted())
      throw InputError("", 0, std::string("--") + k, "applies only to the lhs-* methods, not to --method " + vm["method"].as<std::string>());
  if (vm["start-points"].as<std::string>() != "auto")
    o.start_points = static_cast<int>(*integer_option(vm, "start-points", 1, std::min<long long>(100000, o.budget)));
  if (vm["local-budget"].as<std::string>() != "auto")
    o.local_budget = static_cast<long>(*integer_option(vm, "local-budget", 1, 1000000));
  const search::FalsifyResult r = search::falsify(base, o, cache);
  if (r.already_complete) return kExitOk;
  if (r.interrupted) return interrupted("falsify", r.evaluations, o.out);
  if (vm.count("json")) std::cout << search::format_falsify(r, true);
  else std::cout << search::format_falsify(r, false);
  return kExitOk;
}

int cmd_rare(const std::vector<std::string>& args) {
  po::options_description d("rare options");
  add_common(d);
  d.add_options()("method", po::value<std::string>()->default_value("ce"),
                  "ce (cross-entropy importance sampling), subset (subset simulation) or is (importance sampling around --from's failures)")(
      "sampler", po::value<std::string>()->default_value("mma"),
      "subset: conditional sampling, mma (modified Metropolis) or acs (adaptive conditional sampling)")(
      "samples-per-level", number_value("1000"), "N: samples per subset level, or per cross-entropy stage")(
      "p0", number_value("0.1"), "level probability (N x p0 chains per level); ce: the elite fraction rho")(
      "max-levels", number_value("10"), "levels at most, level 0 (direct Monte Carlo) included; ce: stages at most")(
      "final-samples", number_value("0"), "ce, is: the fresh importance sample the estimate is made from (0: N; is: 1000)")(
      "components", number_value("4"), "ce: the mixture's components at most (K by BIC); with --from, the starts taken at most")(
      "noise-check", number_value("20"),
      "subset: the passing samples nearest the boundary flown again under fresh noise, to flag a CoV the noise makes unreliable (0: none)")(
      "noise-draws", number_value("5"), "subset: the fresh noise draws per checked sample")(
      "from", po::value<std::string>(), "ce, is: start from this falsify or rare file's failing rows nearest the origin, moved to the failure boundary");
  po::positional_options_description pos;
  pos.add("campaign", 1);
  const Parsed p = parse("rare", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  const std::string method = vm["method"].as<std::string>();
  if (method != "subset" && method != "ce" && method != "is")
    throw InputError("", 0, "--method", "'" + escaped_excerpt(method) + "' is not one of: subset, ce, is");
  if (vm.count("from") && method == "subset") throw InputError("", 0, "--from", "is for --method ce or is");
  search::RareOptions o;
  model::SourceCache cache;
  const campaign::CampaignSpec base = read_common(vm, "rare", args, o, cache);
  try {
    o.method = search::parse_rare_method(vm["sampler"].as<std::string>());
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, "--sampler", e.what());
  }
  o.samples_per_level = static_cast<std::uint32_t>(*integer_option(vm, "samples-per-level", 10, 1000000));
  o.p0 = *number_option(vm, "p0", 1e-6, 0.5);
  o.max_levels = static_cast<int>(*integer_option(vm, "max-levels", 1, 100));
  o.cross_entropy = method == "ce" || method == "is";
  o.importance_only = method == "is";
  if (vm.count("from")) o.from = vm["from"].as<std::string>();
  // An option of the other method would be dropped without a word: refused, as falsify does.
  for (const char* key : {"final-samples", "components"})
    if (!o.cross_entropy && !vm[key].defaulted()) throw InputError("", 0, std::string("--") + key, "applies only to --method ce or is");
  for (const char* key : {"sampler", "noise-check", "noise-draws"})
    if (o.cross_entropy && !vm[key].defaulted()) throw InputError("", 0, std::string("--") + key, "applies only to --method subset");
  // is flies no stage: its one sample is --final-samples (default 1000).
  for (const char* key : {"samples-per-level", "p0", "max-levels"})
    if (o.importance_only && !vm[key].defaulted())
      throw InputError("", 0, std::string("--") + key, "applies to --method ce and subset; is flies --final-samples around --from's failures");
  o.noise_check_points = static_cast<std::uint32_t>(*integer_option(vm, "noise-check", 0, 100000));
  o.noise_draws = static_cast<std::uint32_t>(*integer_option(vm, "noise-draws", 1, 1000));
  // Cross entropy's means stray by about sqrt(d / ESS) where the failure does not set them: in
  // d = 100 the analytic tests pass at N = 4000 per stage, not at 1000 (search/cross_entropy.h).
  if (method == "ce" && base.dispersions.size() >= 50 && o.samples_per_level < 4000)
    std::cerr << "ftcmc rare: warning: " << base.dispersions.size() << " dispersed keys with --samples-per-level " << o.samples_per_level
              << ": cross-entropy IS was measured unreliable there below N = 4000 per stage (d = 100); "
                 "take --samples-per-level 4000 or --method subset\n";
  o.final_samples = static_cast<std::uint32_t>(*integer_option(vm, "final-samples", 0, 1000000));
  o.components = static_cast<int>(*integer_option(vm, "components", 1, 16));
  const search::RareResult r = search::rare(base, o, cache);
  if (r.already_complete) return kExitOk;
  if (r.interrupted) return interrupted("rare", r.flown + r.reused, o.out);
  if (vm.count("json")) std::cout << search::format_rare(r, true);
  else std::cout << search::format_rare(r, false);
  return kExitOk;
}

}  // namespace ftcmc::cli
