#include "cli/commands.h"

#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <unistd.h>

#include "io/aircraft_file.h"
#include "io/ini.h"
#include "io/paths.h"
#include "io/hdf5_file.h"
#include "io/scenario_file.h"
#include "io/run_output.h"
#include "io/campaign_file.h"
#include "io/campaign_output.h"
#include "campaign/runner.h"
#include "perf/bench.h"
#include "sim/metrics.h"
#include "io/timeseries_io.h"
#include "model/plant.h"
#include "sim/open_loop.h"
#include "trim/trim.h"
#include "util/error.h"
#include "util/utc_time.h"
#include "util/json.h"
#include "version.h"

namespace ftcmc::cli {

namespace po = boost::program_options;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitUsage = 2;     // bad input, no trim: nothing written
constexpr int kExitDiverged = 3;  // simulation went non-finite; output up to that time is written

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
    "  replay    ftcmc replay OUT.h5 --run K --out RUN.h5: one campaign run again, with its history\n"
    "  bench     controller throughput: ns per control step, real-time factor, campaign sims/s\n\n"
    "ftcmc <command> --help shows the options of a command; ftcmc --version the version.\n";

struct Parsed {
  po::variables_map vm;
  bool help = false;
};

Parsed parse(const std::string& cmd, const std::vector<std::string>& args, po::options_description& desc,
             const po::positional_options_description* pos = nullptr) {
  desc.add_options()("help,h", "show this help");
  Parsed p;
  try {
    po::command_line_parser parser(args);
    parser.options(desc);
    if (pos) parser.positional(*pos);
    po::store(parser.run(), p.vm);
    po::notify(p.vm);
  } catch (const po::error& e) {
    throw InputError("ftcmc " + cmd + ": " + std::string(e.what()) + " (see ftcmc " + cmd + " --help)");
  }
  p.help = p.vm.count("help") > 0;
  if (p.help) std::cout << "usage: ftcmc " << cmd << " [options]\n\n" << desc;
  return p;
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
  return io::load_aircraft(vm["aircraft"].as<std::string>(), sets_of(vm));
}

std::vector<double> parse_list(const std::string& text, std::size_t n, const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string c; std::getline(ss, c, ',');) {
    const auto x = io::parse_number(c);
    if (!x) throw InputError("", 0, option, "not a number: '" + c + "'");
    v.push_back(*x);
  }
  if (v.size() != n)
    throw InputError("", 0, option, "expected " + std::to_string(n) + " comma-separated numbers, got " + std::to_string(v.size()));
  return v;
}

double require_number(const po::variables_map& vm, const std::string& key) {
  if (!vm.count(key)) throw InputError("", 0, "--" + key, "required option missing");
  return vm[key].as<double>();
}

trim::TrimRequest trim_request(const po::variables_map& vm, const std::string& va_key, const std::string& prefix) {
  trim::TrimRequest req;
  req.Va = require_number(vm, va_key);
  req.gamma = vm[prefix + "gamma"].as<double>();
  if (vm.count(prefix + "radius")) req.radius = vm[prefix + "radius"].as<double>();
  if (!(std::abs(req.gamma) < 1.2)) throw InputError("", 0, "--" + prefix + "gamma", "flight-path angle must be within +/-1.2 rad");
  return req;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string overrides_text(const po::variables_map& vm) {
  std::string s;
  if (vm.count("set"))
    for (const auto& kv : vm["set"].as<std::vector<std::string>>()) s += (s.empty() ? "" : "\n") + kv;
  return s;
}

int cmd_trim(const std::vector<std::string>& args) {
  po::options_description d("trim options");
  add_aircraft_options(d);
  d.add_options()("airspeed", po::value<double>(), "airspeed Va [m/s] (required)")(
      "gamma", po::value<double>()->default_value(0.0), "flight-path angle [rad], climb positive")(
      "radius", po::value<double>(), "turn radius [m]: > 0 right, < 0 left; omit for straight flight")(
      "json", "print JSON (keys Va, alpha, beta, phi, theta, delta_e, delta_a, delta_r, delta_t, residual)");
  const Parsed p = parse("trim", args, d);
  if (p.help) return kExitOk;
  const model::AircraftParams ac = aircraft_from(p.vm);
  const trim::TrimResult t = trim::trim(ac, trim_request(p.vm, "airspeed", ""));
  if (p.vm.count("json")) {
    JsonObject j;
    j.num("Va", t.Va).num("alpha", t.alpha).num("beta", t.beta).num("phi", t.phi).num("theta", t.theta);
    j.num("delta_e", t.controls.delta_e).num("delta_a", t.controls.delta_a).num("delta_r", t.controls.delta_r);
    j.num("delta_t", t.controls.delta_t).num("residual", t.residual);
    j.str("aircraft", ac.name).str("method", t.method).num("iterations", t.iterations);
    std::cout << j.str() << "\n";
  } else {
    const double d2r = 180.0 / 3.14159265358979323846;
    std::printf("trim of %s at Va = %.4g m/s (%s, %d iterations)\n", ac.name.c_str(), t.Va, t.method.c_str(), t.iterations);
    std::printf("  alpha   %+.8f rad  (%+.4f deg)\n  beta    %+.8f rad  (%+.4f deg)\n", t.alpha, t.alpha * d2r, t.beta, t.beta * d2r);
    std::printf("  phi     %+.8f rad  (%+.4f deg)\n  theta   %+.8f rad  (%+.4f deg)\n", t.phi, t.phi * d2r, t.theta, t.theta * d2r);
    std::printf("  delta_e %+.8f rad  (%+.4f deg)\n  delta_a %+.8f rad  (%+.4f deg)\n", t.controls.delta_e,
                t.controls.delta_e * d2r, t.controls.delta_a, t.controls.delta_a * d2r);
    std::printf("  delta_r %+.8f rad  (%+.4f deg)\n  delta_t %.8f\n", t.controls.delta_r, t.controls.delta_r * d2r, t.controls.delta_t);
    std::printf("  residual ||xdot - xdot*|| = %.3e\n", t.residual);
  }
  return kExitOk;
}

int cmd_eval(const std::vector<std::string>& args) {
  po::options_description d("eval options");
  add_aircraft_options(d);
  d.add_options()("state", po::value<std::string>(), "\"pn,pe,pd,u,v,w,phi,theta,psi,p,q,r\" (SI, rad) (required)")(
      "controls", po::value<std::string>(), "\"delta_e,delta_a,delta_r,delta_t\" (rad, throttle 0..1) (required)")(
      "wind", po::value<std::string>(), "steady wind \"wn,we,wd\" [m/s], NED")(
      "eta-ice", po::value<double>()->default_value(0.0), "icing severity eta [-]")("json", "print JSON");
  const Parsed p = parse("eval", args, d);
  if (p.help) return kExitOk;
  const model::AircraftParams ac = aircraft_from(p.vm);
  if (!p.vm.count("state")) throw InputError("", 0, "--state", "required option missing");
  if (!p.vm.count("controls")) throw InputError("", 0, "--controls", "required option missing");
  const auto s = parse_list(p.vm["state"].as<std::string>(), 12, "--state");
  const auto c = parse_list(p.vm["controls"].as<std::string>(), 4, "--controls");
  model::EulerStateVec xe = Eigen::Map<const model::EulerStateVec>(s.data());
  const model::StateVec x = model::state_from_euler(xe);
  const model::Controls u{c[0], c[1], c[2], c[3]};
  model::Environment env;
  if (p.vm.count("wind")) {
    const auto w = parse_list(p.vm["wind"].as<std::string>(), 3, "--wind");
    env.wind_NED = {w[0], w[1], w[2]};
  }
  env.eta_ice = p.vm["eta-ice"].as<double>();
  const model::ForcesMoments fm = model::forces_moments(ac, x, u, env);
  const model::StateVec xd = model::derivatives(ac, x, fm);
  const Eigen::Vector3d er = model::euler_rates(xe[6], xe[7], x.segment<3>(model::idx::p));
  const double dv[12] = {xd[0], xd[1], xd[2], xd[3], xd[4], xd[5], er[0], er[1], er[2], xd[10], xd[11], xd[12]};
  static const char* names[12] = {"pn", "pe", "pd", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r"};
  if (p.vm.count("json")) {
    JsonObject air, der, j;
    air.num("Va", fm.air.Va).num("alpha", fm.air.alpha).num("beta", fm.air.beta);
    for (int i = 0; i < 12; ++i) der.num(names[i], dv[i]);
    j.array("forces", {fm.f_B[0], fm.f_B[1], fm.f_B[2]}).array("moments", {fm.m_B[0], fm.m_B[1], fm.m_B[2]});
    j.object("airdata", air).object("derivatives", der);
    j.num("thrust", fm.thrust_N).num("prop_torque", fm.prop_torque_Nm);
    std::cout << j.str() << "\n";
  } else {
    std::printf("forces  [N]   fx %+.10g  fy %+.10g  fz %+.10g\n", fm.f_B[0], fm.f_B[1], fm.f_B[2]);
    std::printf("moments [N m] l  %+.10g  m  %+.10g  n  %+.10g\n", fm.m_B[0], fm.m_B[1], fm.m_B[2]);
    std::printf("airdata       Va %.10g m/s  alpha %+.10g rad  beta %+.10g rad\n", fm.air.Va, fm.air.alpha, fm.air.beta);
    std::printf("propeller     thrust %+.10g N  torque %+.10g N m\n", fm.thrust_N, fm.prop_torque_Nm);
    std::printf("derivatives\n");
    for (int i = 0; i < 12; ++i) std::printf("  d%-6s/dt %+.12g\n", names[i], dv[i]);
  }
  return kExitOk;
}

int cmd_simulate_scenario(const std::vector<std::string>& args) {
  po::options_description d("simulate SCENARIO.ini options (closed loop)");
  d.add_options()("scenario", po::value<std::string>(), "scenario: shipped name (paper) or path to an INI file")(
      "out", po::value<std::string>(), "HDF5 output file (required)")(
      "set", po::value<std::vector<std::string>>()->composing(), "override a scenario key: --set section.key=value (repeatable)")(
      "force", "overwrite an existing output file")("quiet", "no summary on stdout");
  po::positional_options_description pos;
  pos.add("scenario", 1);
  const Parsed p = parse("simulate", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  if (!vm.count("out")) throw InputError("", 0, "--out", "required option missing");
  const std::string out = vm["out"].as<std::string>();
  if (std::filesystem::exists(out) && !vm.count("force"))
    throw InputError(out, 0, "--out", "output exists; pass --force to overwrite");
  if (!vm.count("scenario")) throw InputError("", 0, "scenario", "give the scenario file");
  const io::LoadedScenario ls = io::load_scenario(vm["scenario"].as<std::string>(), sets_of(vm));
  const sim::Scenario& sc = ls.scenario;
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(sc);
  const sim::RunMetrics m = sim::compute_metrics(r.series, sc);

  std::string cmdline = "ftcmc simulate";
  for (const auto& a : args) cmdline += " " + a;
  {
    const std::map<std::string, std::string> attrs = {
        {"format_version", "1"}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT},
        {"created", utc_now()}, {"command", cmdline}, {"scenario", ls.path}, {"scenario_text", ls.text},
        {"aircraft", sc.aircraft.name}, {"aircraft_file", read_text(sc.aircraft.source_path)},
        {"variant", sim::variant_name(sc.controller.variant)}, {"status", sim::status_name(r.status)},
        {"reason", r.reason}};
    io::write_run_h5(out, r, m, attrs);
  }
  if (!vm.count("quiet")) {
    const double d = 180.0 / 3.14159265358979323846;
    std::printf("%s, variant %s, %.2f s flown: %s%s%s\n", ls.path.c_str(), sim::variant_name(sc.controller.variant), r.t_end_s,
                sim::status_name(r.status), r.reason.empty() ? "" : " - ", r.reason.c_str());
    std::printf("NDO: l1 = %.4g, l2 = %.4g (each axis); eigenvalues", r.ndo.gains.l1[0], r.ndo.gains.l2[0]);
    for (const auto& e : r.ndo.eigenvalues) std::printf(" %.4g%+.4gj", e.real(), e.imag());
    std::printf("; DC gain diag %.6f %.6f %.6f\n", r.ndo.dc_gain(0, 0), r.ndo.dc_gain(1, 1), r.ndo.dc_gain(2, 2));
    const char* ax[3] = {"phi", "theta", "psi"};
    for (int i = 0; i < 3; ++i)
      std::printf("tracking %-5s from %5.1f s: RMS %.3f deg, max %.3f deg\n", ax[i], m.tracking[i].from_s, m.tracking[i].rms * d, m.tracking[i].max * d);
    const char* gy[3] = {"p", "q", "r"};
    for (int i = 0; i < 3; ++i)
      if (m.gyro_estimate[i].samples)
        std::printf("gyro fault %s estimate from %5.1f s: RMS error %.4f deg/s\n", gy[i], m.gyro_estimate[i].from_s, m.gyro_estimate[i].rms * d);
    const char* su[3] = {"elevator", "aileron", "rudder"};
    for (int i = 0; i < 3; ++i)
      if (m.actuator_estimate[i].samples)
        std::printf("%-8s fault estimate %5.1f-%5.1f s: RMS error %.3f deg = %.0f %% of the fault RMS %.3f deg\n", su[i],
                    m.actuator_estimate[i].from_s, m.actuator_estimate[i].to_s, m.actuator_estimate[i].rms * d,
                    100 * m.actuator_estimate[i].rms / std::max(m.actuator_fault_rms[i], 1e-12), m.actuator_fault_rms[i] * d);
    std::printf("max surface: elevator %.2f deg, aileron %.2f deg, rudder %.2f deg\n", m.max_surface[0] * d, m.max_surface[1] * d, m.max_surface[2] * d);
  }
  if (!r.finite) {
    std::cerr << "ftcmc simulate: the state went non-finite at t = " << r.t_end_s << " s; " << out << " holds the history up to then\n";
    return kExitDiverged;
  }
  return kExitOk;
}

int cmd_simulate(const std::vector<std::string>& args) {
  if (!args.empty() && !args[0].empty() && args[0][0] != '-') return cmd_simulate_scenario(args);
  po::options_description d("simulate options (open loop)");
  add_aircraft_options(d);
  d.add_options()("initial-state", po::value<std::string>(), "\"pn,pe,pd,u,v,w,phi,theta,psi,p,q,r\" (SI, rad)")(
      "trim-airspeed", po::value<double>(), "start from the trim at this airspeed [m/s] instead")(
      "trim-gamma", po::value<double>()->default_value(0.0), "flight-path angle of that trim [rad]")(
      "trim-radius", po::value<double>(), "turn radius of that trim [m]")(
      "altitude", po::value<double>()->default_value(100.0), "height of the trimmed start [m]")(
      "inputs", po::value<std::string>(), "CSV t,delta_e,delta_a,delta_r,delta_t, held between rows (required)")(
      "relative-inputs", "the table holds offsets from the trim controls (with --trim-airspeed)")(
      "duration", po::value<double>(), "simulated time [s] (required)")(
      "out", po::value<std::string>(), "HDF5 output file (required)")(
      "csv", po::value<std::string>(), "also write the time histories as CSV")(
      "integrator", po::value<std::string>()->default_value("rk4"), "rk4 | arkode | arkode-adaptive | cvode")(
      "dt", po::value<double>()->default_value(0.005), "sample and hold period [s]; fixed-step size")(
      "actuators", po::value<std::string>()->default_value("ideal"),
      "ideal: the table is the applied deflection; servo: commands to the servo model")(
      "wind", po::value<std::string>(), "steady wind \"wn,we,wd\" [m/s], NED")(
      "gusts", "add Dryden gusts (low altitude, light)")("seed", po::value<std::uint64_t>()->default_value(1), "gust seed")(
      "eta-ice", po::value<double>()->default_value(0.0), "final icing severity eta [-]")(
      "ice-onset", po::value<double>()->default_value(0.0), "icing onset [s]")(
      "ice-transient", po::value<double>()->default_value(0.0), "icing ramp time [s]")(
      "force", "overwrite an existing output file");
  const Parsed p = parse("simulate", args, d);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  const model::AircraftParams ac = aircraft_from(vm);
  for (const char* k : {"inputs", "duration", "out"})
    if (!vm.count(k)) throw InputError("", 0, std::string("--") + k, "required option missing");
  if (vm.count("initial-state") == vm.count("trim-airspeed"))
    throw InputError("", 0, "--initial-state", "give exactly one of --initial-state and --trim-airspeed");

  sim::OpenLoopOptions opt;
  opt.duration_s = vm["duration"].as<double>();
  opt.dt_s = vm["dt"].as<double>();
  if (!(opt.duration_s > 0)) throw InputError("", 0, "--duration", "must be > 0");
  if (!(opt.dt_s > 0) || opt.dt_s > opt.duration_s) throw InputError("", 0, "--dt", "must be > 0 and <= duration");
  opt.integrator = sim::parse_integrator(vm["integrator"].as<std::string>());
  const std::string act = vm["actuators"].as<std::string>();
  if (act != "ideal" && act != "servo") throw InputError("", 0, "--actuators", "'" + act + "' is not one of: ideal, servo");
  opt.actuators = act == "servo" ? sim::ActuatorMode::Servo : sim::ActuatorMode::Ideal;
  if (vm.count("wind")) {
    const auto w = parse_list(vm["wind"].as<std::string>(), 3, "--wind");
    opt.wind_NED = {w[0], w[1], w[2]};
  }
  opt.gusts = vm.count("gusts") > 0;
  opt.seed = vm["seed"].as<std::uint64_t>();
  opt.icing = {vm["ice-onset"].as<double>(), vm["ice-transient"].as<double>(), vm["eta-ice"].as<double>()};
  if (opt.icing.eta_final < 0) throw InputError("", 0, "--eta-ice", "must be >= 0");
  if (opt.icing.transient_s < 0) throw InputError("", 0, "--ice-transient", "must be >= 0");

  const std::string out = vm["out"].as<std::string>();
  if (std::filesystem::exists(out) && !vm.count("force"))
    throw InputError(out, 0, "--out", "output exists; pass --force to overwrite");
  const std::string inputs_path = vm["inputs"].as<std::string>();
  sim::InputTable inputs = io::read_input_table(inputs_path);
  const bool relative = vm.count("relative-inputs") > 0;
  if (relative && !vm.count("trim-airspeed"))
    throw InputError("", 0, "--relative-inputs", "needs --trim-airspeed (offsets are from the trim)");

  model::StateVec x0;
  std::string start;
  if (vm.count("trim-airspeed")) {
    trim::TrimRequest req = trim_request(vm, "trim-airspeed", "trim-");
    req.altitude_m = vm["altitude"].as<double>();
    const trim::TrimResult t = trim::trim(ac, req);
    x0 = t.state;
    io::offset_and_check_input_table(inputs, relative ? t.controls : model::Controls{}, inputs_path);
    char buf[160];
    std::snprintf(buf, sizeof buf, "trim at Va %g m/s, gamma %g rad, residual %.2e", req.Va, req.gamma, t.residual);
    start = buf;
  } else {
    const auto s = parse_list(vm["initial-state"].as<std::string>(), 12, "--initial-state");
    x0 = model::state_from_euler(Eigen::Map<const model::EulerStateVec>(s.data()));
    io::offset_and_check_input_table(inputs, model::Controls{}, inputs_path);
    start = "initial state " + vm["initial-state"].as<std::string>();
  }

  const sim::OpenLoopResult r = sim::simulate_open_loop(ac, x0, inputs, opt);
  std::string cmdline = "ftcmc simulate";
  for (const auto& a : args) cmdline += " " + a;
  std::map<std::string, std::string> attrs = {
      {"format_version", "1"}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT},
      {"created", utc_now()}, {"command", cmdline}, {"aircraft", ac.name}, {"initial", start},
      {"integrator", sim::integrator_name(opt.integrator)}, {"dt", JsonObject::number(opt.dt_s)},
      {"aircraft_file", read_text(ac.source_path)}, {"aircraft_overrides", overrides_text(vm)},
      {"actuators", act}, {"inputs", inputs_path + (relative ? " (offsets from trim)" : "")}, {"status", r.finite ? "ok" : "non_finite"}};
  io::write_timeseries_h5(out, r.series, attrs);
  if (vm.count("csv")) io::write_timeseries_csv(vm["csv"].as<std::string>(), r.series);
  if (!r.finite) {
    std::cerr << "ftcmc simulate: the state went non-finite before t = " << r.t_end_s << " s; " << out
              << " holds the history up to then\n";
    return kExitDiverged;
  }
  std::cerr << "ftcmc simulate: " << r.series.size() << " samples to " << out << "\n";
  return kExitOk;
}

int cmd_campaign(const std::vector<std::string>& args) {
  po::options_description d("campaign options");
  d.add_options()("campaign", po::value<std::string>(), "campaign file (or a shipped name: smoke, paper_robustness, ...)")(
      "out", po::value<std::string>(), "HDF5 output file (required)")(
      "threads", po::value<int>()->default_value(0), "worker threads (0 = number of cores)")(
      "runs", po::value<long>(), "override campaign.runs")("seed", po::value<long long>(), "override campaign.seed")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key: campaign.*, dispersions.*, failure.*, output.* of the campaign, or any scenario key (repeatable)")(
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
  io::CampaignOverrides ov;
  ov.sets = sets_of(vm);
  if (vm.count("runs")) {
    ov.runs = vm["runs"].as<long>();
    if (ov.runs < 1) throw InputError("", 0, "--runs", "must be >= 1");
  }
  if (vm.count("seed")) {
    ov.seed = vm["seed"].as<long long>();
    if (ov.seed < 0) throw InputError("", 0, "--seed", "must be >= 0");
  }
  const int threads = vm["threads"].as<int>();
  if (threads < 0) throw InputError("", 0, "--threads", "must be >= 0");
  io::SourceCache cache;
  const campaign::CampaignSpec c = io::load_campaign(vm["campaign"].as<std::string>(), ov, &cache);
  campaign::RunnerOptions o;
  o.threads = threads;
  o.out = vm["out"].as<std::string>();
  o.resume = vm.count("resume") > 0;
  o.force = vm.count("force") > 0;
  o.quiet = vm.count("quiet") > 0;
  const campaign::RunnerReport r = campaign::run_campaign(c, o, cache);
  if (r.interrupted && !r.complete) {
    std::fprintf(stderr, "ftcmc campaign: interrupted; %s holds the completed runs; continue with --resume\n", o.out.c_str());
    return 130;
  }
  if (!o.quiet) {
    std::fprintf(stderr, "ftcmc campaign: %ld simulations in %.1f s (%.1f sims/s) -> %s\n", r.simulations_done, r.wall_s,
                 r.simulations_done / std::max(r.wall_s, 1e-9), o.out.c_str());
    std::cout << io::format_summary(io::read_summary(o.out), false);
  }
  return kExitOk;
}

int cmd_bench(const std::vector<std::string>& args) {
  po::options_description d("bench options");
  d.add_options()("threads", po::value<int>()->default_value(0), "campaign threads (0 = number of cores)")(
      "runs", po::value<long>()->default_value(50), "runs of paper_robustness (x 4 variants) for the campaign figure")(
      "json", "print JSON");
  const Parsed p = parse("bench", args, d);
  if (p.help) return kExitOk;
  perf::BenchOptions o;
  o.threads = p.vm["threads"].as<int>();
  o.campaign_runs = p.vm["runs"].as<long>();
  if (o.threads < 0) throw InputError("", 0, "--threads", "must be >= 0");
  if (o.campaign_runs < 1) throw InputError("", 0, "--runs", "must be >= 1");
  std::cout << perf::format_bench(perf::run_bench(o), p.vm.count("json") > 0);
  return kExitOk;
}

int cmd_summary(const std::vector<std::string>& args) {
  po::options_description d("summary options");
  d.add_options()("file", po::value<std::string>(), "campaign output (HDF5)")("json", "print JSON");
  po::positional_options_description pos;
  pos.add("file", 1);
  const Parsed p = parse("summary", args, d, &pos);
  if (p.help) return kExitOk;
  if (!p.vm.count("file")) throw InputError("", 0, "file", "give the campaign output file");
  const std::string f = p.vm["file"].as<std::string>();
  if (!std::filesystem::exists(f)) throw InputError(f, 0, "", "no such file");
  if (!io::h5_has_object(f, "/summary/variants")) throw InputError(f, 0, "", "not an ftcmc campaign output (no /summary)");
  std::cout << io::format_summary(io::read_summary(f), p.vm.count("json") > 0);
  return kExitOk;
}

int cmd_replay(const std::vector<std::string>& args) {
  po::options_description d("replay options");
  d.add_options()("file", po::value<std::string>(), "campaign output (HDF5)")("run", po::value<long>(), "run index K (required)")(
      "variant", po::value<std::string>(), "variant name (default: every variant of the campaign, the first written)")(
      "out", po::value<std::string>(), "HDF5 output of the replayed run (required)")("force", "overwrite --out");
  po::positional_options_description pos;
  pos.add("file", 1);
  const Parsed p = parse("replay", args, d, &pos);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  for (const char* k : {"file", "run", "out"})
    if (!vm.count(k)) throw InputError("", 0, std::string("--") + k, "required option missing");
  const std::string f = vm["file"].as<std::string>(), out = vm["out"].as<std::string>();
  if (!std::filesystem::exists(f)) throw InputError(f, 0, "", "no such file");
  if (std::filesystem::exists(out) && !vm.count("force")) throw InputError(out, 0, "--out", "output exists; pass --force");
  // Rebuild the campaign from the copies stored in the file alone.
  const auto tmp = std::filesystem::temp_directory_path() / ("ftcmc-replay-" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  struct Cleanup {
    std::filesystem::path p;
    ~Cleanup() { std::filesystem::remove_all(p); }
  } cleanup{tmp};
  auto dump = [&](const std::string& name, const std::string& attr) {
    const std::string path = (tmp / name).string();
    std::ofstream(path) << io::h5_read_string_attribute(f, "/", attr);
    return path;
  };
  const std::string scen = dump("scenario.ini", "scenario_text");
  const std::string ac = dump("aircraft.ini", "aircraft_text");
  const std::string kp = dump("kprime.csv", "kprime_text");
  io::IniDoc doc = io::IniDoc::parse_string(io::h5_read_string_attribute(f, "/", "campaign_effective"), f + ":campaign_effective");
  doc.set("campaign.scenario", scen);
  doc.set("aircraft.file", ac);
  doc.set("aircraft.icing.kprime_file", kp);
  io::SourceCache cache;
  const campaign::CampaignSpec c = io::read_campaign(doc, tmp.string(), &cache);
  const long k = vm["run"].as<long>();
  if (k < 0 || k >= c.runs) throw InputError(f, 0, "--run", "run " + std::to_string(k) + " is outside 0.." + std::to_string(c.runs - 1));
  std::uint32_t vi = 0;
  if (vm.count("variant")) {
    const std::string v = vm["variant"].as<std::string>();
    bool found = false;
    for (std::uint32_t i = 0; i < c.variants.size(); ++i)
      if (v == sim::variant_name(c.variants[i])) vi = i, found = true;
    if (!found) throw InputError(f, 0, "--variant", "'" + v + "' is not a variant of this campaign");
  }
  sim::ClosedLoopResult full;
  const campaign::DesignSampler sampler = campaign::campaign_sampler(c);
  campaign::RunRecord rec = campaign::simulate_run(c, sampler, static_cast<std::uint64_t>(k), vi, cache, true, &full, /*full_rate=*/true);
  // Compare with the campaign's row.
  const auto runs = io::h5_read_int_dataset(f, "/runs/run"), vars = io::h5_read_int_dataset(f, "/runs/variant");
  long row = -1;
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i] == k && vars[i] == static_cast<std::int64_t>(vi)) row = static_cast<long>(i);
  int mismatches = 0;
  if (row >= 0) {
    for (int i = 0; i < campaign::kMetricCount; ++i) {
      const auto& fld = campaign::metric_fields()[static_cast<std::size_t>(i)];
      if (std::string(fld.name) == "wall_time") continue;
      const double a = io::h5_read_dataset(f, std::string("/runs/") + fld.name)[static_cast<std::size_t>(row)];
      const double b = rec.metrics[static_cast<std::size_t>(i)];
      if (!(a == b || (std::isnan(a) && std::isnan(b)))) {
        ++mismatches;
        std::fprintf(stderr, "ftcmc replay: %s differs: campaign %.17g, replay %.17g\n", fld.name, a, b);
      }
    }
    const auto st = io::h5_read_int_dataset(f, "/runs/status")[static_cast<std::size_t>(row)];
    if (st != rec.status) ++mismatches;
  }
  if (full.series.size() > 0) {
    const sim::Scenario s = io::campaign_scenario(c, campaign::run_overrides(c, sampler.point(static_cast<std::uint64_t>(k))), c.variants[vi], static_cast<std::uint64_t>(k), &cache);
    const sim::RunMetrics m = sim::compute_metrics(full.series, s);
    const std::map<std::string, std::string> attrs = {
        {"format_version", "1"}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT}, {"created", utc_now()},
        {"command", "ftcmc replay " + f + " --run " + std::to_string(k)}, {"scenario", f + " run " + std::to_string(k)},
        {"scenario_text", io::h5_read_string_attribute(f, "/", "scenario_text")}, {"aircraft", s.aircraft.name},
        {"variant", sim::variant_name(c.variants[vi])}, {"status", sim::status_name(full.status)}, {"reason", full.reason},
        {"run", std::to_string(k)}};
    io::write_run_h5(out, full, m, attrs);
  }
  std::printf("replayed run %ld, variant %s: %s%s%s; metrics %s the campaign's row\n", k, sim::variant_name(c.variants[vi]),
              sim::status_name(static_cast<sim::RunStatus>(rec.status)), rec.reason.empty() ? "" : " - ", rec.reason.c_str(),
              row < 0 ? "(no row: the run is not in the file)" : mismatches == 0 ? "bit-identical to" : "DIFFER from");
  return row >= 0 && mismatches > 0 ? 1 : kExitOk;
}

}  // namespace

int run_cli(const std::vector<std::string>& args) {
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
    if (cmd == "replay") return cmd_replay(rest);
    if (cmd == "bench") return cmd_bench(rest);
    std::cerr << "ftcmc: unknown command '" << cmd << "'\n\n" << kUsage;
    return kExitUsage;
  } catch (const InputError& e) {
    std::cerr << "ftcmc: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const SolveError& e) {
    std::cerr << "ftcmc: error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "ftcmc: error: " << e.what() << "\n";
    return kExitUsage;
  }
}

}  // namespace ftcmc::cli
