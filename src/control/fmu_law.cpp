#include "control/fmu_law.h"

#include <algorithm>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <type_traits>

#include <Eigen/LU>

#include "control/fmu.h"
#include "control/ndi.h"
#include "control/settings.h"
#include "model/plant.h"
#include "util/error.h"

namespace ftcmc::control {

namespace {

constexpr int kInputs = 15;  // fmu_inputs().size(), the length of input_values' array

}  // namespace

const std::vector<FmuSignal>& fmu_inputs() {
  static const std::vector<FmuSignal> s = {
      {"p_m_rad_s", "rad/s", "roll rate measured by the gyro (body x), faults and noise included"},
      {"q_m_rad_s", "rad/s", "pitch rate measured (body y)"},
      {"r_m_rad_s", "rad/s", "yaw rate measured (body z)"},
      {"phi_m_rad", "rad", "roll angle measured"},
      {"theta_m_rad", "rad", "pitch angle measured"},
      {"psi_m_rad", "rad", "heading measured"},
      {"Va_m_m_s", "m/s", "airspeed from the pitot"},
      {"alpha_m_rad", "rad", "angle of attack from the vane"},
      {"beta_m_rad", "rad", "sideslip from the vane"},
      {"phi_d_rad", "rad", "roll reference (absolute)"},
      {"theta_d_rad", "rad", "pitch reference (absolute)"},
      {"psi_d_rad", "rad", "heading reference (absolute)"},
      {"phi_dot_d_rad_s", "rad/s", "roll reference rate"},
      {"theta_dot_d_rad_s", "rad/s", "pitch reference rate"},
      {"psi_dot_d_rad_s", "rad/s", "heading reference rate"}};
  return s;
}

const std::vector<FmuSignal>& fmu_outputs() {
  static const std::vector<FmuSignal> s = {
      {"delta_e_cmd_rad", "rad", "elevator command (required; the loop clamps it to the limit)"},
      {"delta_a_cmd_rad", "rad", "aileron command (required)"},
      {"delta_r_cmd_rad", "rad", "rudder command (required)"},
      {"throttle_cmd", "1", "throttle in [0, 1]; without it ftcmc's airspeed hold ([airspeed]) flies the throttle"},
      {"delta_e_unsat_rad", "rad", "elevator command before the law's own saturation (for the saturation metrics)"},
      {"delta_a_unsat_rad", "rad", "aileron command before saturation"},
      {"delta_r_unsat_rad", "rad", "rudder command before saturation"},
      {"fault_est_e_rad", "rad", "estimated elevator fault delta_fa (for the estimate-error metrics)"},
      {"fault_est_a_rad", "rad", "estimated aileron fault"},
      {"fault_est_r_rad", "rad", "estimated rudder fault"},
      {"gyro_fault_est_p_rad_s", "rad/s", "estimated roll-gyro fault f_s"},
      {"gyro_fault_est_q_rad_s", "rad/s", "estimated pitch-gyro fault"},
      {"gyro_fault_est_r_rad_s", "rad/s", "estimated yaw-gyro fault"}};
  return s;
}

const std::vector<FmuSignal>& fmu_context_parameters() {
  static const std::vector<FmuSignal> s = {
      {"ftcmc_dt_s", "s", "control period (the step of fmi2DoStep)"},
      {"ftcmc_Va_trim_m_s", "m/s", "trim airspeed"},
      {"ftcmc_alpha_trim_rad", "rad", "trim angle of attack"},
      {"ftcmc_trim_delta_e_rad", "rad", "trim elevator"},
      {"ftcmc_trim_delta_a_rad", "rad", "trim aileron"},
      {"ftcmc_trim_delta_r_rad", "rad", "trim rudder"},
      {"ftcmc_trim_throttle", "1", "trim throttle"},
      {"ftcmc_delta_e_max_rad", "rad", "elevator limit"},
      {"ftcmc_delta_a_max_rad", "rad", "aileron limit"},
      {"ftcmc_delta_r_max_rad", "rad", "rudder limit"},
      {"ftcmc_G_11", "rad s^2/rad", "G = M_delta(trim)^-1 I, row 1 column 1: surface deflection per angular acceleration at the trim point"},
      {"ftcmc_G_12", "rad s^2/rad", "G row 1 column 2"},
      {"ftcmc_G_13", "rad s^2/rad", "G row 1 column 3"},
      {"ftcmc_G_21", "rad s^2/rad", "G row 2 column 1"},
      {"ftcmc_G_22", "rad s^2/rad", "G row 2 column 2"},
      {"ftcmc_G_23", "rad s^2/rad", "G row 2 column 3"},
      {"ftcmc_G_31", "rad s^2/rad", "G row 3 column 1"},
      {"ftcmc_G_32", "rad s^2/rad", "G row 3 column 2"},
      {"ftcmc_G_33", "rad s^2/rad", "G row 3 column 3"}};
  return s;
}

std::string fmu_param_key(const std::string& name) {
  std::string k = "fmu.param.";
  for (char c : name) k += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
  return k;
}

namespace {

using fmu::Causality;
using fmu::Variability;
using fmu::VarType;

// What a configured FMU law hands its runs: the unit, which variable is which signal, the values of
// the parameters the scenario sets.
struct Binding {
  std::shared_ptr<const fmu::Unit> unit;
  std::vector<fmi2ValueReference> in_vr;
  std::vector<int> in_signal;   // index into fmu_inputs() per in_vr
  std::vector<fmi2ValueReference> out_vr;
  std::vector<int> out_signal;  // index into fmu_outputs() per out_vr
  std::vector<fmi2ValueReference> ctx_vr;
  std::vector<int> ctx_signal;
  std::vector<fmi2ValueReference> real_vr, int_vr, bool_vr;
  std::vector<fmi2Real> real_val;
  std::vector<fmi2Integer> int_val;
  std::vector<fmi2Boolean> bool_val;
  bool has_throttle = false;
  AirspeedHoldGains airspeed;
};

// The loop's values of the inputs, in fmu_inputs() order.
void input_values(const ControllerInput& in, double* v) {
  const sensors::Measurements& m = *in.meas;
  const AttitudeReference& r = *in.ref;
  for (int i = 0; i < 3; ++i) {
    v[i] = m.omega_m[i];
    v[3 + i] = m.Phi_m[i];
    v[9 + i] = r.Phi_d[i];
    v[12 + i] = r.Phi_dot_d[i];
  }
  v[6] = m.Va_m;
  v[7] = m.alpha_m;
  v[8] = m.beta_m;
}

const char* status_name(fmi2Status s) {
  switch (s) {
    case fmi2OK: return "fmi2OK";
    case fmi2Warning: return "fmi2Warning";
    case fmi2Discard: return "fmi2Discard";
    case fmi2Error: return "fmi2Error";
    case fmi2Fatal: return "fmi2Fatal";
    case fmi2Pending: return "fmi2Pending";
  }
  return "an unknown status";
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
  }
  return "a signal";
}

Eigen::Matrix3d effectiveness_inverse(const ControllerContext& ctx) {
  // The effectiveness at the trim point of the law's clean model, as the C++ PD example computes it.
  const model::AirData air{ctx.Va_trim, ctx.trim->alpha, 0.0};
  const model::MomentModel mm = model::moment_model(*ctx.aircraft, ctx.aircraft->aero, air, Eigen::Vector3d::Zero(), ctx.trim->controls.delta_t);
  return mm.M_adelta.inverse() * inertia_matrix(*ctx.aircraft);
}

double context_value(const ControllerContext& ctx, const Eigen::Matrix3d& G, int i) {
  const auto& act = ctx.aircraft->actuators;
  switch (i) {
    case 0: return ctx.dt_s;
    case 1: return ctx.Va_trim;
    case 2: return ctx.trim->alpha;
    case 3: return ctx.trim->controls.delta_e;
    case 4: return ctx.trim->controls.delta_a;
    case 5: return ctx.trim->controls.delta_r;
    case 6: return ctx.trim->controls.delta_t;
    case 7: return act.elevator.max_rad;
    case 8: return act.aileron.max_rad;
    case 9: return act.rudder.max_rad;
    default: return G((i - 10) / 3, (i - 10) % 3);
  }
}

class FmuLaw final : public Controller {
 public:
  FmuLaw(const ControllerContext& ctx, std::shared_ptr<const Binding> b)
      : b_(std::move(b)), api_(b_->unit->api()),
        callbacks_{&FmuLaw::logger, &std::calloc, &std::free, nullptr, this},
        hold_(b_->airspeed, ctx.Va_trim, ctx.trim->controls.delta_t) {
    const fmu::Unit& u = *b_->unit;
    if (const std::string why = u.poisoned(); !why.empty()) throw LawFailure(why);
    in_buf_.resize(b_->in_vr.size());
    out_buf_.resize(b_->out_vr.size());
    // An FMU that allows one instance per process holds this until its run ends: the other workers wait.
    if (u.description().once_per_process) {
      once_ = std::unique_lock<std::mutex>(u.instance_mutex());
      if (const std::string why = u.poisoned(); !why.empty()) throw LawFailure(why);  // while it waited
    }
    const std::string& guid = u.description().guid;
    const std::string& res = u.resource_uri();
    c_ = guarded("fmi2Instantiate", 0, [&] { return api_.instantiate("ftcmc", fmi2CoSimulation, guid.c_str(), res.c_str(), &callbacks_, fmi2False, fmi2False); });
    if (!c_) throw LawFailure(message("fmi2Instantiate returned no instance", 0));
    try {
      std::vector<double> ctxv(b_->ctx_vr.size());
      const Eigen::Matrix3d G = effectiveness_inverse(ctx);
      for (std::size_t i = 0; i < ctxv.size(); ++i) ctxv[i] = context_value(ctx, G, b_->ctx_signal[i]);
      // ftcmc's trim point, then the scenario's parameters; an empty set is not called (some FMUs
      // refuse a null array even with a count of 0).
      if (!ctxv.empty())
        check("fmi2SetReal", 0, guarded("fmi2SetReal", 0, [&] { return api_.set_real(c_, b_->ctx_vr.data(), ctxv.size(), ctxv.data()); }));
      if (!b_->real_vr.empty())
        check("fmi2SetReal", 0, guarded("fmi2SetReal", 0, [&] { return api_.set_real(c_, b_->real_vr.data(), b_->real_vr.size(), b_->real_val.data()); }));
      if (!b_->int_vr.empty())
        check("fmi2SetInteger", 0, guarded("fmi2SetInteger", 0, [&] { return api_.set_integer(c_, b_->int_vr.data(), b_->int_vr.size(), b_->int_val.data()); }));
      if (!b_->bool_vr.empty())
        check("fmi2SetBoolean", 0, guarded("fmi2SetBoolean", 0, [&] { return api_.set_boolean(c_, b_->bool_vr.data(), b_->bool_vr.size(), b_->bool_val.data()); }));
      check("fmi2SetupExperiment", 0, guarded("fmi2SetupExperiment", 0, [&] { return api_.setup_experiment(c_, fmi2False, 0.0, 0.0, fmi2False, 0.0); }));
      check("fmi2EnterInitializationMode", 0, guarded("fmi2EnterInitializationMode", 0, [&] { return api_.enter_initialization_mode(c_); }));
      check("fmi2ExitInitializationMode", 0, guarded("fmi2ExitInitializationMode", 0, [&] { return api_.exit_initialization_mode(c_); }));
      initialized_ = true;
    } catch (...) {
      release();
      throw;
    }
  }
  ~FmuLaw() override { release(); }

  ControllerOutput step(const ControllerInput& in) override {
    double v[kInputs];
    input_values(in, v);
    for (std::size_t i = 0; i < in_buf_.size(); ++i) in_buf_[i] = v[b_->in_signal[i]];
    // One guarded call per period: set the inputs, step, read the outputs.
    const char* calling = "fmi2SetReal";  // the call in progress, for a failure's or a crash's message
    const fmi2Status st = guarded(calling, in.t_s, [&] {
      fmi2Status s = in_buf_.empty() ? fmi2OK : api_.set_real(c_, b_->in_vr.data(), in_buf_.size(), in_buf_.data());
      if (s != fmi2OK) return s;
      calling = "fmi2DoStep";
      s = api_.do_step(c_, in.t_s, in.dt_s, fmi2True);
      if (s != fmi2OK) return s;
      calling = "fmi2GetReal";
      return api_.get_real(c_, b_->out_vr.data(), out_buf_.size(), out_buf_.data());
    });
    if (st != fmi2OK) check(calling, in.t_s, st);
    ControllerOutput out;
    for (std::size_t j = 0; j < out_buf_.size(); ++j) {
      const double x = out_buf_[j];
      const int s = b_->out_signal[j];
      if (s < 3) out.surface_cmd_rad[s] = x;
      else if (s == 3) out.throttle_cmd = x;
      else if (s < 7) out.surface_unsat_rad[s - 4] = x;
      else if (s < 10) out.actuator_fault_est_rad[s - 7] = x;
      else out.gyro_fault_est_rad_s[s - 10] = x;
    }
    if (!b_->has_throttle) out.throttle_cmd = hold_.step(in.meas->Va_m, in.dt_s);
    return out;
  }

 private:
  static void logger(fmi2ComponentEnvironment env, fmi2String, fmi2Status status, fmi2String category, fmi2String message, ...) {
    auto* self = static_cast<FmuLaw*>(env);
    if (!self || !message) return;
    // The last message of the worst status logged: what a failure's reason quotes.
    if (status < self->log_status_) return;
    self->log_status_ = status;
    int n = std::snprintf(self->log_, sizeof self->log_, "%s%s", category && *category ? category : "", category && *category ? ": " : "");
    if (n < 0 || n >= static_cast<int>(sizeof self->log_)) n = 0;
    va_list ap;
    va_start(ap, message);
    std::vsnprintf(self->log_ + n, sizeof self->log_ - static_cast<std::size_t>(n), message, ap);
    va_end(ap);
  }

  // `what` is read only after a fault: the call that was in progress.
  template <class F, class R = std::invoke_result_t<F&>>
  R guarded(const char* const& what, double t, F&& f) {
    // FMI 2.0, 2.1.3: after another instance's fmi2Fatal (or a crash of a once-per-process FMU) no
    // function of any instance may be called, this one's included: it ends here, not freed.
    if (b_->unit->is_poisoned()) {
      crashed_ = true;
      throw LawFailure(b_->unit->poisoned());
    }
    struct Call {
      std::remove_reference_t<F>* f;
      R result;
    } call{&f, R{}};
    int sig = 0;
    // A C++ exception thrown through the FMI's C interface is the FMU's bug; caught here, not across frames of C.
    bool threw = false;
    struct Trampoline {
      Call* call;
      bool* threw;
    } tr{&call, &threw};
    if (!fmu::call_guarded(
            [](void* p) {
              auto* x = static_cast<Trampoline*>(p);
              try {
                x->call->result = (*x->call->f)();
              } catch (...) {
                *x->threw = true;
              }
            },
            &tr, &sig)) {
      crashed_ = true;
      char b[200];
      std::snprintf(b, sizeof b, "the FMU crashed (%s) in %s at t = %g s; its instance is abandoned", signal_name(sig), what, t);
      // One instance per process: with this one abandoned, not freed, no other may be made.
      if (b_->unit->description().once_per_process)
        b_->unit->poison(std::string("an earlier run crashed this once-per-process FMU (") + signal_name(sig) + " in " + what +
                         "): no new instance can be made");
      throw LawFailure(b);
    }
    if (threw) {
      crashed_ = true;
      throw LawFailure(std::string("the FMU threw a C++ exception out of ") + what + "; its instance is abandoned");
    }
    return call.result;
  }

  std::string message(const std::string& what, double t) const {
    char b[64];
    std::snprintf(b, sizeof b, " at t = %g s", t);
    return what + b + (log_[0] ? std::string(": ") + log_ : std::string());
  }

  void check(const char* what, double t, fmi2Status st) {
    if (st == fmi2OK) return;
    const std::string m = message(std::string(what) + " returned " + status_name(st), t);
    if (st == fmi2Error) failed_ = true;
    if (st == fmi2Fatal) {
      // FMI 2.0, 2.1.3: after fmi2Fatal no function of any instance of the FMU may be called.
      crashed_ = true;
      b_->unit->poison(std::string("an earlier run got fmi2Fatal from ") + what + " (FMI 2.0: no further call into the FMU in this process)");
    }
    throw LawFailure(m);
  }

  void release() noexcept {
    if (!c_) return;
    if (!crashed_) {
      try {
        if (initialized_ && !failed_) (void)guarded("fmi2Terminate", 0, [&] { return api_.terminate(c_); });
        if (!crashed_)
          guarded("fmi2FreeInstance", 0, [&] {
            api_.free_instance(c_);
            return 0;
          });
        if (!crashed_) {
          c_ = nullptr;
          return;
        }
      } catch (...) {  // a crash or an exception in Terminate or FreeInstance (LawFailure), or no memory for its message
      }
    }
    // A crashed instance is left as it is (calling into it could crash again), and kept: its memory
    // is the process's until exit, not lost (in a list never destroyed, which a leak check at exit
    // still finds).
    static std::mutex m;
    static auto* abandoned = new std::vector<fmi2Component>;
    try {
      const std::lock_guard<std::mutex> l(m);
      abandoned->push_back(c_);
    } catch (...) {  // out of memory: the instance is lost, as it would be anyway
    }
    c_ = nullptr;
  }

  std::shared_ptr<const Binding> b_;
  const fmu::Api& api_;
  const fmi2CallbackFunctions callbacks_;
  std::unique_lock<std::mutex> once_;
  fmi2Component c_ = nullptr;
  std::vector<double> in_buf_, out_buf_;
  AirspeedHold hold_;
  bool initialized_ = false, crashed_ = false, failed_ = false;
  fmi2Status log_status_ = fmi2OK;
  char log_[240] = {};
};

// ---- configure ------------------------------------------------------------------------------------

std::string fmu_file_of(io::IniReader& r) {
  const io::KeyValue v = r.value("fmu.path");
  const std::string& p = v.string();
  namespace fs = std::filesystem;
  if (fs::path(p).is_absolute()) return p;
  // Relative to the file that names it; from --set (or a drawn value), to the working directory.
  std::error_code ec;
  if (!v.origin().empty() && fs::is_regular_file(v.origin(), ec)) return (fs::path(v.origin()).parent_path() / p).string();
  return p;
}

std::string names_of(const std::vector<std::string>& v, std::size_t at_most = 20) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < at_most; ++i) s += (s.empty() ? "" : ", ") + v[i];
  if (v.size() > at_most) s += ", ...";
  return s.empty() ? "none" : s;
}

LawSetup configure_fmu(io::IniReader& r, const LawEnvironment&) {
  const std::vector<std::string> param_keys = r.keys_under("fmu.param."), map_keys = r.keys_under("fmu.map.");
  auto binding = std::make_shared<Binding>();
  binding->airspeed = read_airspeed_hold(r);
  if (!r.has("fmu.path")) {
    for (const std::string& k : param_keys) r.fail(k, "there is no FMU to set it in: set fmu.path");
    for (const std::string& k : map_keys) r.fail(k, "there is no FMU to map it to: set fmu.path");
    if (r.has("fmu.sha256")) r.fail("fmu.sha256", "there is no FMU to check: set fmu.path");
    if (r.has("fmu.unfed")) r.fail("fmu.unfed", "there is no FMU: set fmu.path");
    ControllerSettingsProblem p{"no FMU to fly: set fmu.path = <your law>.fmu (an FMI 2.0 co-simulation FMU; docs/controller.md)", {}, "controller.variant"};
    return LawSetup(ControllerFactory([](const ControllerContext&) -> std::unique_ptr<Controller> { throw LawFailure("fmu: no fmu.path set"); }), p);
  }
  const std::string file = fmu_file_of(r);
  try {
    binding->unit = fmu::Unit::load(file);
  } catch (const InputError& e) {
    r.fail("fmu.path", e.what());
  } catch (const IoError& e) {
    throw IoError(std::string(e.what()) + " (loading the FMU of fmu.path = " + file + ")");
  }
  const fmu::Unit& u = *binding->unit;
  const fmu::Description& d = u.description();
  const std::string where = u.path() + ":modelDescription.xml";
  auto refuse = [&](const fmu::Variable& v, const std::string& msg) {
    r.fail("fmu.path", InputError(where, v.line, v.name, msg).what());
  };
  if (r.has("fmu.sha256")) {
    const std::string want = r.string("fmu.sha256");
    if (want != u.sha256())
      r.fail("fmu.sha256", u.path() + " has SHA-256 " + u.sha256() + ", not " + want +
                               ": it is not the FMU that was flown (rebuilt or replaced); fly the FMU with that hash, or a new campaign");
  }

  // The signals: each one's FMU variable, by default its own name.
  auto mapped = [&](const FmuSignal& s, bool* explicit_map) {
    const std::string k = std::string("fmu.map.") + s.name;
    *explicit_map = r.has(k);
    return *explicit_map ? r.string(k) : std::string(s.name);
  };
  std::vector<std::string> known_signals;
  for (const auto* table : {&fmu_inputs(), &fmu_outputs(), &fmu_context_parameters()})
    for (const auto& s : *table) known_signals.push_back(s.name);
  for (const std::string& k : map_keys) {
    const std::string sig = k.substr(8);
    if (std::find(known_signals.begin(), known_signals.end(), sig) == known_signals.end())
      r.fail(k, "'" + escaped_excerpt(sig) + "' is not a signal of ftcmc's (docs/controller.md has the table)");
  }
  std::vector<const fmu::Variable*> bound;
  auto need = [&](const fmu::Variable& v, const FmuSignal& s, Causality c, const char* role) {
    if (v.causality != c)
      refuse(v, std::string("has causality ") + fmu::causality_name(v.causality) + ", but ftcmc " + role + " it as " + s.name +
                    " and needs causality " + fmu::causality_name(c));
    if (v.type != VarType::Real) refuse(v, std::string("is ") + fmu::type_name(v.type) + ", but " + s.name + " is a Real");
    const bool fixed = v.variability == Variability::Fixed || v.variability == Variability::Tunable;
    const bool varies = v.variability == Variability::Continuous || v.variability == Variability::Discrete ||
                        (c == Causality::Output && v.variability == Variability::Constant);  // a constant output reads fine
    if (c == Causality::Parameter ? !fixed : !varies)
      refuse(v, std::string("has variability ") + fmu::variability_name(v.variability) + ", but as " + s.name + " it must be " +
                    (c == Causality::Parameter ? "fixed or tunable" : c == Causality::Output ? "constant, discrete or continuous" : "discrete or continuous"));
    bound.push_back(&v);
  };
  auto bind = [&](const std::vector<FmuSignal>& table, Causality c, const char* role, std::vector<fmi2ValueReference>& vrs, std::vector<int>& idx,
                  int required) {
    for (std::size_t i = 0; i < table.size(); ++i) {
      bool explicit_map = false;
      const std::string name = mapped(table[i], &explicit_map);
      const fmu::Variable* v = d.find(name);
      if (!v) {
        if (explicit_map) r.fail(std::string("fmu.map.") + table[i].name, "names '" + escaped_excerpt(name) + "', which " + where + " does not declare");
        if (static_cast<int>(i) < required)
          r.fail("fmu.path", InputError(where, 0, name, std::string("is not declared, and ftcmc reads the law's ") + table[i].meaning +
                                                            " from it (name the FMU's output in [fmu.map] " + table[i].name + " = ...)")
                                 .what());
        continue;
      }
      need(*v, table[i], c, role);
      vrs.push_back(v->vr);
      idx.push_back(static_cast<int>(i));
    }
  };
  bind(fmu_inputs(), Causality::Input, "feeds", binding->in_vr, binding->in_signal, 0);
  bind(fmu_outputs(), Causality::Output, "reads", binding->out_vr, binding->out_signal, 3);
  bind(fmu_context_parameters(), Causality::Parameter, "sets", binding->ctx_vr, binding->ctx_signal, 0);
  binding->has_throttle = std::find(binding->out_signal.begin(), binding->out_signal.end(), 3) != binding->out_signal.end();
  // One signal per input (two would be set in one call, the last winning).
  for (std::size_t i = 0; i < binding->in_vr.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (binding->in_vr[i] == binding->in_vr[j])
        r.fail(std::string("fmu.map.") + fmu_inputs()[static_cast<std::size_t>(binding->in_signal[i])].name,
               "feeds the FMU's input that " + std::string(fmu_inputs()[static_cast<std::size_t>(binding->in_signal[j])].name) + " feeds already");
  // Every input the FMU declares must be fed, or listed in fmu.unfed: held at its start value.
  const std::vector<std::string> unfed = r.list_or("fmu.unfed", {});
  for (const std::string& n : unfed) {
    const fmu::Variable* v = d.find(n);
    if (!v || v->causality != Causality::Input) r.fail("fmu.unfed", "'" + escaped_excerpt(n) + "' is not an input of " + u.path());
    if (!v->has_start) r.fail("fmu.unfed", "input '" + n + "' has no start value to hold");
    if (std::find(bound.begin(), bound.end(), v) != bound.end()) r.fail("fmu.unfed", "input '" + n + "' is fed by a signal of ftcmc's");
  }
  for (const auto& v : d.variables)
    if (v.causality == Causality::Input && std::find(bound.begin(), bound.end(), &v) == bound.end() &&
        std::find(unfed.begin(), unfed.end(), v.name) == unfed.end())
      refuse(v, "is an input that ftcmc does not feed: name the ftcmc signal it is in [fmu.map] (<signal> = " + v.name + "; signals: " +
                    names_of(std::vector<std::string>(known_signals.begin(), known_signals.begin() + kInputs)) +
                    "), or hold it at its start value with fmu.unfed = " + v.name);

  // The parameters the scenario sets: fmu.param.<name>.
  std::vector<std::string> settable;
  std::map<std::string, const fmu::Variable*> by_key;
  for (const auto& v : d.variables) {
    if (v.causality != Causality::Parameter || std::find(bound.begin(), bound.end(), &v) != bound.end()) continue;
    const std::string k = fmu_param_key(v.name);
    if (v.type == VarType::String) continue;
    if (const auto [it, fresh] = by_key.emplace(k, &v); !fresh) {
      if (r.has(k))
        r.fail(k, "names two parameters of " + u.path() + ", '" + it->second->name + "' and '" + v.name +
                      "' (their names differ only in characters a key cannot hold)");
      continue;
    }
    settable.push_back(k.substr(10));
    if (!r.has(k)) continue;
    if (v.variability != Variability::Fixed && v.variability != Variability::Tunable)
      r.fail(k, "parameter '" + v.name + "' has variability " + fmu::variability_name(v.variability) + ": only fixed and tunable ones can be set");
    if (v.type == VarType::Real) {
      binding->real_vr.push_back(v.vr);
      binding->real_val.push_back(r.number(k));
    } else if (v.type == VarType::Boolean) {
      binding->bool_vr.push_back(v.vr);
      binding->bool_val.push_back(r.boolean_or(k, false) ? fmi2True : fmi2False);
    } else {
      binding->int_vr.push_back(v.vr);
      binding->int_val.push_back(static_cast<fmi2Integer>(r.integer(k, std::numeric_limits<fmi2Integer>::min(), std::numeric_limits<fmi2Integer>::max())));
    }
  }
  for (const std::string& k : param_keys) {
    if (std::find(settable.begin(), settable.end(), k.substr(10)) != settable.end()) continue;
    const fmu::Variable* v = nullptr;
    for (const auto& x : d.variables)
      if (fmu_param_key(x.name) == k) v = &x;
    if (v && std::find(bound.begin(), bound.end(), v) != bound.end()) r.fail(k, "is set by ftcmc (" + v->name + " is a signal of the contract)");
    if (v) r.fail(k, "'" + v->name + "' of " + u.path() + " is not a parameter ftcmc can set (causality " + fmu::causality_name(v->causality) + ", " + fmu::type_name(v->type) + ")");
    r.fail(k, u.path() + " has no parameter '" + escaped_excerpt(k.substr(10)) + "' (its parameters: " + names_of(settable) + ")");
  }

  LawSetup setup(ControllerFactory([binding](const ControllerContext& c) -> std::unique_ptr<Controller> { return std::make_unique<FmuLaw>(c, binding); }));
  setup.pinned = {{"fmu.path", u.path()}, {"fmu.sha256", u.sha256()}};
  setup.provenance = {{"fmu_path", u.path()}, {"fmu_sha256", u.sha256()}, {"fmu_model_name", d.model_name},
                      {"fmu_guid", d.guid}, {"fmu_generation_tool", d.generation_tool}};
  setup.exclusive = d.once_per_process;
  return setup;
}

}  // namespace

std::vector<double> context_parameter_values(const ControllerContext& ctx) {
  const Eigen::Matrix3d G = effectiveness_inverse(ctx);
  std::vector<double> v(fmu_context_parameters().size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = context_value(ctx, G, static_cast<int>(i));
  return v;
}

ControllerInfo fmu_law_info() {
  ControllerInfo i;
  i.name = "fmu";
  i.section = "fmu";
  i.summary = "an FMI 2.0 co-simulation FMU as the law (fmu.path; Simulink and other FMI tools export one); estimates if it outputs them";
  i.fault_estimates = false;  // known only from an FMU's description: NaN where it has no such output
  i.gyro_estimates = false;
  declare_settings(i, {airspeed_setting_keys()});
  i.key_units_of = [](const std::string& key) -> std::optional<std::string> {
    if (key.rfind("fmu.param.", 0) != 0 || key.size() == 10) return std::nullopt;
    for (const auto& u : fmu::Unit::loaded())
      for (const auto& v : u->description().variables)
        if (v.causality == fmu::Causality::Parameter && fmu_param_key(v.name) == key) return v.unit.empty() ? std::string("1") : v.unit;
    return std::string("1");
  };
  i.configure = configure_fmu;
  return i;
}

}  // namespace ftcmc::control
