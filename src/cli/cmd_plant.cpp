// trim, eval and simulate (open loop and closed loop).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>

#include "cli/commands.h"
#include "campaign/validity.h"
#include "cli/options.h"
#include "campaign/keys.h"
#include "control/controller.h"
#include "sim/run_output.h"
#include "sim/scenario_file.h"
#include "sim/timeseries_io.h"
#include "model/plant.h"
#include "sim/metrics.h"
#include "sim/open_loop.h"
#include "trim/trim.h"
#include "util/error.h"
#include "util/json.h"
#include "util/utc_time.h"
#include "util/vmath.h"
#include "version.h"
#include "util/units.h"

namespace ftcmc::cli {

namespace {

constexpr double kMaxAirspeed = 1000, kMaxDuration = 1e7;

trim::TrimRequest trim_request(const po::variables_map& vm, const std::string& va_key, const std::string& prefix) {
  trim::TrimRequest req;
  req.Va = required_number(vm, va_key, 0, kMaxAirspeed);
  if (!(req.Va > 0)) throw InputError("", 0, "--" + va_key, "must be > 0");
  req.gamma = *number_option(vm, prefix + "gamma", -1.2, 1.2);
  if (!(std::abs(req.gamma) < 1.2)) throw InputError("", 0, "--" + prefix + "gamma", "flight-path angle must be within +/-1.2 rad");
  if (const auto r = number_option(vm, prefix + "radius", -1e7, 1e7)) {
    if (std::abs(*r) < 1) throw InputError("", 0, "--" + prefix + "radius", "a turn radius is at least 1 m (omit it for straight flight)");
    req.radius = *r;
  }
  return req;
}

}  // namespace

int cmd_trim(const std::vector<std::string>& args) {
  po::options_description d("trim options");
  add_aircraft_options(d);
  d.add_options()("airspeed", number_value(), "airspeed Va [m/s] (required)")(
      "gamma", number_value("0"), "flight-path angle [rad], climb positive")(
      "radius", number_value(), "turn radius [m]: > 0 right, < 0 left; omit for straight flight")(
      "json", "print JSON (keys Va, alpha, beta, phi, theta, delta_e, delta_a, delta_r, delta_t, residual)");
  const Parsed p = parse("trim", args, d);
  if (p.help) return kExitOk;
  const trim::TrimRequest req = trim_request(p.vm, "airspeed", "");
  const model::AircraftParams ac = aircraft_from(p.vm);
  const trim::TrimResult t = trim::trim(ac, req);
  if (p.vm.count("json")) {
    JsonObject j;
    j.num("Va", t.Va).num("alpha", t.alpha).num("beta", t.beta).num("phi", t.phi).num("theta", t.theta);
    j.num("delta_e", t.controls.delta_e).num("delta_a", t.controls.delta_a).num("delta_r", t.controls.delta_r);
    j.num("delta_t", t.controls.delta_t).num("residual", t.residual);
    j.str("aircraft", ac.name).str("method", t.method).num("iterations", t.iterations);
    std::cout << j.str() << "\n";
  } else {
    const double deg_per_rad = units::kDegPerRad;
    std::printf("trim of %s at Va = %.4g m/s (%s, %d iterations)\n", ac.name.c_str(), t.Va, t.method.c_str(), t.iterations);
    std::printf("  alpha   %+.8f rad  (%+.4f deg)\n  beta    %+.8f rad  (%+.4f deg)\n", t.alpha, t.alpha * deg_per_rad, t.beta, t.beta * deg_per_rad);
    std::printf("  phi     %+.8f rad  (%+.4f deg)\n  theta   %+.8f rad  (%+.4f deg)\n", t.phi, t.phi * deg_per_rad, t.theta, t.theta * deg_per_rad);
    std::printf("  delta_e %+.8f rad  (%+.4f deg)\n  delta_a %+.8f rad  (%+.4f deg)\n", t.controls.delta_e,
                t.controls.delta_e * deg_per_rad, t.controls.delta_a, t.controls.delta_a * deg_per_rad);
    std::printf("  delta_r %+.8f rad  (%+.4f deg)\n  delta_t %.8f\n", t.controls.delta_r, t.controls.delta_r * deg_per_rad, t.controls.delta_t);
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
      "eta-ice", number_value("0"), "icing severity eta [-], 0..1")("json", "print JSON");
  const Parsed p = parse("eval", args, d);
  if (p.help) return kExitOk;
  const auto s = parse_list(required_string(p.vm, "state"), 12, "--state");
  const auto c = parse_list(required_string(p.vm, "controls"), 4, "--controls");
  model::Environment env;
  env.eta_ice = *number_option(p.vm, "eta-ice", 0, 1);
  if (p.vm.count("wind")) {
    const auto w = parse_list(p.vm["wind"].as<std::string>(), 3, "--wind");
    env.wind_NED = {w[0], w[1], w[2]};
  }
  const model::AircraftParams ac = aircraft_from(p.vm);
  model::EulerStateVec xe = Eigen::Map<const model::EulerStateVec>(s.data());
  const model::StateVec x = model::state_from_euler(xe);
  const model::Controls u{c[0], c[1], c[2], c[3]};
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

namespace {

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
  const std::string out = required_string(vm, "out");
  if (!vm.count("scenario")) throw InputError("", 0, "scenario", "give the scenario file");
  const sim::LoadedScenario ls = sim::load_scenario(vm["scenario"].as<std::string>(), sets_of(vm));
  const sim::Scenario& sc = ls.scenario;
  const io::OutputClaim claim = check_output(out, vm.count("force") > 0, {ls.path, sc.aircraft.source_path, sc.aircraft.icing_kprime_path});
  // Inputs past a model's data range: flown (the user may mean it), said and recorded.
  std::string validity;
  for (const auto& line : campaign::scenario_validity(sc)) {
    std::fprintf(stderr, "ftcmc simulate: warning: %s\n", line.c_str());
    validity += line + "\n";
  }
  const sim::ClosedLoopResult r = sim::simulate_closed_loop(sc);
  const sim::RunMetrics m = sim::compute_metrics(r.series, sc);
  {
    std::map<std::string, std::string> attrs = {
        {"format_version", "1"}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT}, {"math", vm::kMathName},
        {"created", utc_now()}, {"command", command_line("simulate", args)}, {"scenario", ls.path}, {"scenario_text", ls.text},
        {"aircraft", sc.aircraft.name}, {"aircraft_file", read_text(sc.aircraft.source_path)},
        {"kprime_text", read_text(sc.aircraft.icing_kprime_path)},
        {"variant", sc.controller.variant}, {"status", sim::status_name(r.status)},
        {"reason", r.reason}};
    if (!validity.empty()) attrs["validity"] = validity;
    for (const auto& [k, v] : sim::law_provenance(sc)) attrs[k] = v;
    sim::write_run_h5(out, r, m, attrs);
  }
  if (!vm.count("quiet")) {
    const double d = units::kDegPerRad;
    std::printf("%s, variant %s, %.2f s flown: %s%s%s\n", ls.path.c_str(), sc.controller.variant.c_str(), r.t_end_s,
                sim::status_name(r.status), r.reason.empty() ? "" : " - ", r.reason.c_str());
    if (r.ndo) {
      std::printf("NDO: l1 = %.4g, l2 = %.4g (each axis); eigenvalues", r.ndo->gains.l1[0], r.ndo->gains.l2[0]);
      for (const auto& e : r.ndo->eigenvalues) std::printf(" %.4g%+.4gj", e.real(), e.imag());
      std::printf("; DC gain diag %.6f %.6f %.6f\n", r.ndo->dc_gain(0, 0), r.ndo->dc_gain(1, 1), r.ndo->dc_gain(2, 2));
    }
    if (r.series.channels().empty()) std::printf("no history kept (simulation.log = none): windowed metrics not computed\n");
    const char* ax[3] = {"phi", "theta", "psi"};
    for (int i = 0; i < 3; ++i)
      if (m.tracking[i].samples)
        std::printf("tracking %-5s from %5.1f s: RMS %.3f deg, max %.3f deg\n", ax[i], m.tracking[i].from_s, m.tracking[i].rms * d, m.tracking[i].max * d);
    const char* gy[3] = {"p", "q", "r"};
    for (int i = 0; i < 3; ++i)
      if (m.gyro_estimate[i].samples && std::isnan(m.gyro_estimate[i].rms))
        std::printf("gyro fault %s estimate: none (the law makes no gyro-fault estimate)\n", gy[i]);
      else if (m.gyro_estimate[i].samples)
        std::printf("gyro fault %s estimate from %5.1f s: RMS error %.4f deg/s\n", gy[i], m.gyro_estimate[i].from_s, m.gyro_estimate[i].rms * d);
    const char* su[3] = {"elevator", "aileron", "rudder"};
    for (int i = 0; i < 3; ++i)
      if (m.actuator_estimate[i].samples && std::isnan(m.actuator_estimate[i].rms))
        std::printf("%-8s fault estimate: none (the law makes no actuator-fault estimate)\n", su[i]);
      else if (m.actuator_estimate[i].samples)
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

}  // namespace

int cmd_simulate(const std::vector<std::string>& args) {
  if (!args.empty() && !args[0].empty() && args[0][0] != '-') return cmd_simulate_scenario(args);
  // Help without a scenario: both forms, the closed loop (what most users fly) first.
  if (std::any_of(args.begin(), args.end(), [](const std::string& a) { return a == "--help" || a == "-h"; })) {
    std::cout << "ftcmc simulate SCENARIO.ini --out RUN.h5 ...: the closed loop of a scenario file (shipped name or path)\n";
    cmd_simulate_scenario({"--help"});
    std::cout << "\nftcmc simulate --inputs TABLE.csv --duration T --out RUN.h5 ...: the open loop from a table of controls\n";
  }
  po::options_description d("simulate options (open loop)");
  add_aircraft_options(d);
  d.add_options()("initial-state", po::value<std::string>(), "\"pn,pe,pd,u,v,w,phi,theta,psi,p,q,r\" (SI, rad)")(
      "trim-airspeed", number_value(), "start from the trim at this airspeed [m/s] instead")(
      "trim-gamma", number_value("0"), "flight-path angle of that trim [rad]")(
      "trim-radius", number_value(), "turn radius of that trim [m]")(
      "altitude", number_value("100"), "height of the trimmed start [m]")(
      "inputs", po::value<std::string>(), "CSV t,delta_e,delta_a,delta_r,delta_t, held between rows (required)")(
      "relative-inputs", "the table holds offsets from the trim controls (with --trim-airspeed)")(
      "duration", number_value(), "simulated time [s] (required)")(
      "out", po::value<std::string>(), "HDF5 output file (required)")(
      "csv", po::value<std::string>(), "also write the time histories as CSV")(
      "integrator", po::value<std::string>()->default_value("rk4"), "rk4 | arkode | arkode-adaptive | cvode")(
      "dt", number_value("0.005"), "sample and hold period [s]; fixed-step size")(
      "actuators", po::value<std::string>()->default_value("ideal"),
      "ideal: the table is the applied deflection; servo: commands to the servo model")(
      "wind", po::value<std::string>(), "steady wind \"wn,we,wd\" [m/s], NED")(
      "gusts", "add Dryden gusts (low altitude, light)")("seed", number_value("1"), "gust seed")(
      "eta-ice", number_value("0"), "final icing severity eta [-], 0..1")(
      "ice-onset", number_value("0"), "icing onset [s]")(
      "ice-transient", number_value("0"), "icing ramp time [s]")(
      "force", "overwrite an existing output file");
  const Parsed p = parse("simulate", args, d);
  if (p.help) return kExitOk;
  const auto& vm = p.vm;
  for (const char* k : {"inputs", "duration", "out"})
    if (!vm.count(k)) throw InputError("", 0, std::string("--") + k, "required option missing");
  if (vm.count("initial-state") == vm.count("trim-airspeed"))
    throw InputError("", 0, "--initial-state", "give exactly one of --initial-state and --trim-airspeed");

  sim::OpenLoopOptions opt;
  opt.duration_s = required_number(vm, "duration", 0, kMaxDuration);
  opt.dt_s = *number_option(vm, "dt", 0, kMaxDuration);
  if (!(opt.duration_s > 0)) throw InputError("", 0, "--duration", "must be > 0");
  if (!(opt.dt_s > 0) || opt.dt_s > opt.duration_s) throw InputError("", 0, "--dt", "must be > 0 and <= duration");
  {  // The history is held in memory: refuse one that would not fit, before flying it.
    const double bytes = (opt.duration_s / opt.dt_s + 1) * static_cast<double>(sim::open_loop_channels().size()) * sizeof(double);
    if (bytes > static_cast<double>(sim::kMaxHistoryBytes)) {
      char b[200];
      std::snprintf(b, sizeof b, "%.6g s at dt = %.6g s keeps %.4g MB of history, above the %zu MiB limit; raise --dt or shorten the run",
                    opt.duration_s, opt.dt_s, bytes / 1e6, sim::kMaxHistoryBytes >> 20);
      throw InputError("", 0, "--duration", b);
    }
  }
  opt.integrator = sim::parse_integrator(vm["integrator"].as<std::string>());
  const std::string act = vm["actuators"].as<std::string>();
  if (act != "ideal" && act != "servo") throw InputError("", 0, "--actuators", "'" + escaped_excerpt(act) + "' is not one of: ideal, servo");
  opt.actuators = act == "servo" ? sim::ActuatorMode::Servo : sim::ActuatorMode::Ideal;
  if (vm.count("wind")) {
    const auto w = parse_list(vm["wind"].as<std::string>(), 3, "--wind");
    for (double x : w)
      if (std::abs(x) > 200) throw InputError("", 0, "--wind", "must be within +/-200 m/s");
    opt.wind_NED = {w[0], w[1], w[2]};
  }
  opt.gusts = vm.count("gusts") > 0;
  opt.seed = static_cast<std::uint64_t>(*integer_option(vm, "seed", 0, std::numeric_limits<long long>::max()));
  opt.icing = {*number_option(vm, "ice-onset", 0, kMaxDuration), *number_option(vm, "ice-transient", 0, kMaxDuration),
               *number_option(vm, "eta-ice", 0, 1)};

  const std::string out = vm["out"].as<std::string>();
  const std::string inputs_path = vm["inputs"].as<std::string>();
  const bool relative = vm.count("relative-inputs") > 0;
  if (relative && !vm.count("trim-airspeed"))
    throw InputError("", 0, "--relative-inputs", "needs --trim-airspeed (offsets are from the trim)");
  const model::AircraftParams ac = aircraft_from(vm);
  std::vector<std::string> inputs{inputs_path, ac.source_path, ac.icing_kprime_path};
  const io::OutputClaim claim = check_output(out, vm.count("force") > 0, inputs);
  std::optional<io::OutputClaim> csv_claim;
  if (vm.count("csv")) csv_claim.emplace(vm["csv"].as<std::string>(), inputs, "--csv", true);
  sim::InputTable table = sim::read_input_table(inputs_path);

  model::StateVec x0;
  std::string start;
  if (vm.count("trim-airspeed")) {
    trim::TrimRequest req = trim_request(vm, "trim-airspeed", "trim-");
    req.altitude_m = *number_option(vm, "altitude", -1e3, 1e5);
    const trim::TrimResult t = trim::trim(ac, req);
    x0 = t.state;
    sim::offset_and_check_input_table(table, relative ? t.controls : model::Controls{}, inputs_path);
    char buf[160];
    std::snprintf(buf, sizeof buf, "trim at Va %g m/s, gamma %g rad, residual %.2e", req.Va, req.gamma, t.residual);
    start = buf;
  } else {
    const auto s = parse_list(vm["initial-state"].as<std::string>(), 12, "--initial-state");
    x0 = model::state_from_euler(Eigen::Map<const model::EulerStateVec>(s.data()));
    sim::offset_and_check_input_table(table, model::Controls{}, inputs_path);
    start = "initial state " + vm["initial-state"].as<std::string>();
  }

  const sim::OpenLoopResult r = sim::simulate_open_loop(ac, x0, table, opt);
  std::map<std::string, std::string> attrs = {
      {"format_version", "1"}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT}, {"math", vm::kMathName},
      {"created", utc_now()}, {"command", command_line("simulate", args)}, {"aircraft", ac.name}, {"initial", start},
      {"integrator", sim::integrator_name(opt.integrator)}, {"dt", JsonObject::number(opt.dt_s)},
      {"aircraft_file", read_text(ac.source_path)}, {"aircraft_overrides", overrides_text(vm)},
      {"kprime_text", read_text(ac.icing_kprime_path)}, {"inputs_text", read_text(inputs_path)},
      {"actuators", act}, {"inputs", inputs_path + (relative ? " (offsets from trim)" : "")}, {"status", r.finite ? "ok" : "non_finite"}};
  sim::write_timeseries_h5(out, r.series, attrs);
  if (vm.count("csv")) sim::write_timeseries_csv(vm["csv"].as<std::string>(), r.series);
  if (!r.finite) {
    std::cerr << "ftcmc simulate: the state went non-finite before t = " << r.t_end_s << " s; " << out
              << " holds the history up to then\n";
    return kExitDiverged;
  }
  std::cerr << "ftcmc simulate: " << r.series.size() << " samples to " << out << "\n";
  return kExitOk;
}

}  // namespace ftcmc::cli

namespace ftcmc::cli {

int cmd_controllers(const std::vector<std::string>& args) {
  po::options_description d("controllers options");
  d.add_options()("json", "print JSON");
  const Parsed p = parse("controllers", args, d);
  if (p.help) return kExitOk;
  const auto& laws = control::controller_registry().all();
  if (p.vm.count("json")) {
    std::string s = "[";
    for (const auto& l : laws) {
      JsonObject j;
      j.str("name", l.name).str("section", l.section).str("summary", l.summary);
      j.boolean("actuator_fault_estimates", l.fault_estimates).boolean("gyro_fault_estimates", l.gyro_estimates);
      s += (s.size() > 1 ? "," : "") + j.str();
    }
    std::cout << s << "]\n";
    return kExitOk;
  }
  std::printf("%-16s %-13s %-14s %s\n", "name", "settings", "estimates", "summary");
  for (const auto& l : laws) {
    const std::string est = std::string(l.fault_estimates ? "actuator" : "") + (l.fault_estimates && l.gyro_estimates ? "+" : "") +
                            (l.gyro_estimates ? "gyro" : "") + (!l.fault_estimates && !l.gyro_estimates ? "none" : "");
    std::printf("%-16s %-13s %-14s %s\n", l.name.c_str(), l.section.empty() ? "-" : ("[" + l.section + "]").c_str(), est.c_str(), l.summary.c_str());
  }
  return kExitOk;
}

int cmd_keys(const std::vector<std::string>& args) {
  po::options_description d("keys options");
  d.add_options()("json", "print JSON")("markdown", "print the Markdown of docs/scenario-file.md's key classification");
  const Parsed p = parse("keys", args, d);
  if (p.help) return kExitOk;
  const auto keys = campaign::key_listing();
  if (p.vm.count("json")) std::cout << campaign::keys_json(keys);
  else if (p.vm.count("markdown")) std::cout << campaign::keys_markdown(keys);
  else std::cout << campaign::keys_text(keys);
  return kExitOk;
}

}  // namespace ftcmc::cli
