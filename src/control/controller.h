#pragma once
// The control-law interface of the closed loop, and the registry that names the laws.
//
// Each control period the loop reads the sensors, calls Controller::step once, applies the actuator
// faults to its commands, runs the servos and integrates the plant over the period with the servo
// positions held (docs/controller.md). A law is a plain object: it holds its own state, does no I/O
// and sees only what a flight computer would (measurements, reference, period), never the true state.
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <utility>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "control/reference.h"
#include "io/ini.h"
#include "model/aircraft.h"
#include "model/plant_batch.h"
#include "observer/ndo_design.h"
#include "sensors/sensors.h"
#include "trim/trim.h"

namespace ftcmc::control {

/// What a law receives each control period; meas and ref point at the loop's values for this call only.
struct ControllerInput {
  double t_s = 0;                      ///< time of the samples [s]
  double dt_s = 0;                     ///< control period: the commands are held this long [s]
  const sensors::Measurements* meas = nullptr;  ///< gyro [rad/s, body], Euler angles [rad], Va [m/s], alpha, beta [rad]
  const AttitudeReference* ref = nullptr;       ///< Phi_d [rad], Phi_dot_d [rad/s] (absolute, not offsets)
};

/// What it returns. Estimates it does not make stay NaN: the run then stores NaN for their error
/// metrics (no estimate, no error), not an "error" equal to the fault itself.
struct ControllerOutput {
  Eigen::Vector3d surface_cmd_rad = Eigen::Vector3d::Zero();    ///< elevator, aileron, rudder (clamped to the limits by the loop)
  double throttle_cmd = 0;                                     ///< [0, 1] (clamped by the loop)
  Eigen::Vector3d surface_unsat_rad = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  ///< before the law's own saturation (NaN: the command itself)
  Eigen::Vector3d actuator_fault_est_rad = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  ///< estimated delta_fa per surface
  Eigen::Vector3d gyro_fault_est_rad_s = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());    ///< estimated f_s per gyro axis
};

class LawLanes;

class Controller {
 public:
  virtual ~Controller() = default;
  /// Called once per control period, first at t = 0 with the aircraft in trim.
  virtual ControllerOutput step(const ControllerInput& in) = 0;
  /// The NDO this law flies, for the run's provenance (a run file's /ndo); null if it has none.
  virtual const observer::NdoDesign* ndo_design() const { return nullptr; }
  /// The batch form of step, for a lockstep batch of runs on the instruction set `isa`: lanes that
  /// step several laws of this one's kind at once, or null. Null is the default adapter: the batch
  /// calls each run's step() in turn, so a law that has only step flies in lockstep unchanged.
  virtual std::unique_ptr<LawLanes> make_lanes(model::SimdIsa /*isa*/) const { return nullptr; }
};

/// A law's runs stepped several at a time, one per SIMD lane (Controller::make_lanes): the same bits
/// as each run's step(). It holds each lane's numbers from set_lane on; the laws keep their state,
/// which step reads and writes back.
class LawLanes {
 public:
  virtual ~LawLanes() = default;
  virtual int width() const = 0;
  /// Whether `law` can fly in these lanes: its class, and the options that shape its arithmetic.
  virtual bool accepts(const Controller& law) const = 0;
  /// Lane i flies `law` (accepted) from now on.
  virtual void set_lane(int i, const Controller& law) = 0;
  /// One control period of every lane i whose laws[i] is not null (the law set on it), with in[i],
  /// into out[i]. Throws nothing a run could cause.
  virtual void step(Controller* const* laws, const ControllerInput* in, ControllerOutput* out) = 0;
};

/// Everything a law may use to build itself for one run: its model of the aircraft (the scenario's
/// own, without the icing and the faults, which act on the plant only), the trim it starts in and the
/// control period. Its settings are its own: the law read them from the scenario (configure) and its
/// factory holds them. What the pointers point to outlives the law; the context itself is valid only
/// during the factory call, so copy it (it is pointers) or what you need.
struct ControllerContext {
  const model::AircraftParams* aircraft = nullptr;
  const trim::TrimResult* trim = nullptr;
  double Va_trim = 0;   ///< [m/s]
  double dt_s = 0;      ///< control period [s]
};

using ControllerFactory = std::function<std::unique_ptr<Controller>(const ControllerContext&)>;

/// What is wrong with a law's settings at the scenario's control period: the message, and the law's
/// keys that cause it (the reader blames the first one the file writes, else
/// simulation.control_rate). An empty message is no problem. It is reported only where the law
/// flies (a scenario's law, every law a campaign lists), so a slow rate that suits one law does not
/// refuse a file for another's sake.
struct ControllerSettingsProblem {
  std::string message;
  std::vector<std::string> keys;
  std::string fallback_key;  ///< blamed when the file writes none of `keys` ("": simulation.control_rate)
};

/// Thrown by a law's step (or its factory) when it cannot go on, such as an FMU returning an error
/// status: the run ends there as solver_failure with the message as its reason, and the campaign
/// goes on.
class LawFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A law configured from a scenario: the factory of its runs, with its settings inside, and what
/// is wrong with them at the scenario's control period. A law that checks nothing against the period
/// returns its factory alone (it converts).
struct LawSetup {
  LawSetup() = default;
  template <class F, class = std::enable_if_t<std::is_invocable_v<F&, const ControllerContext&>>>
  LawSetup(F f) : factory(std::move(f)) {}  // NOLINT: a factory is a setup without a problem
  LawSetup(ControllerFactory f, ControllerSettingsProblem p) : factory(std::move(f)), problem(std::move(p)) {}
  ControllerFactory factory;
  ControllerSettingsProblem problem;
  /// Keys whose values make a stored text name exactly what flew (an absolute path, a content hash
  /// of a file the law loads): a campaign writes them into its effective text, so that its hash,
  /// resume, merge and replay see a changed file.
  std::vector<std::pair<std::string, std::string>> pinned;
  /// Root attributes of a result file (name, value) describing what the law loaded.
  std::vector<std::pair<std::string, std::string>> provenance;
  /// Each run holds a per-process resource for its whole flight (an FMU that allows one instance per
  /// process, a law in Python): a lockstep batch flies such runs one at a time, never two on one thread.
  bool exclusive = false;
};

/// What a law's configure sees besides its keys.
struct LawEnvironment {
  double dt_s = 0;  ///< the scenario's control period [s]
};

struct ControllerInfo {
  std::string name;      ///< [a-z0-9_], at most 32 characters: what scenario and campaign files write
  std::string section;   ///< its settings section in scenario files ("" if none)
  std::string summary;   ///< one line for `ftcmc controllers` and the docs
  bool fault_estimates = false;  ///< it reports actuator-fault estimates
  bool gyro_estimates = false;   ///< it reports gyro-fault estimates
  /// Reads its settings (its own keys and the shared sections it uses, with the readers of
  /// control/settings.h; InputError with file, line and key when one is bad), checks them against the
  /// control period, and returns the setup of its runs. Called when a scenario file is read, for every
  /// registered law, so a file's keys are checked whichever law flies; a campaign reads its scenario
  /// once and each run's factory call builds one law. `configure` and the factory must be
  /// thread-safe and depend on their inputs only, or results would depend on the thread count.
  std::function<LawSetup(io::IniReader&, const LawEnvironment&)> configure;
  /// Units of its keys ("pd.kp" -> "1/s"), for /runs columns of dispersed settings; "1" if absent.
  std::vector<std::pair<std::string, std::string>> key_units;
  /// Units of the keys it reads beyond key_units, named by a pattern (an FMU's fmu.param.<name>);
  /// nullopt for a key that is not its own. Such keys are parametric.
  std::function<std::optional<std::string>(const std::string& key)> key_units_of;
  /// Its keys that size its state (a network's kernels, its inputs): structural keys of the run
  /// (sim::scenario_key_kind); every other key of a law is parametric.
  std::vector<std::string> structural_keys;
};

class ControllerRegistry {
 public:
  /// Adds a law; throws std::invalid_argument for a bad or taken name or a missing configure.
  void add(ControllerInfo info);
  /// Replaces the law of info.name (a law redefined, as a Python session may); throws
  /// std::invalid_argument if there is none or its configure is missing.
  void replace(ControllerInfo info);
  const ControllerInfo* find(const std::string& name) const;
  const std::vector<ControllerInfo>& all() const { return laws_; }
  /// "ndi, ndi_rbf, ..." for messages.
  std::string names() const;

 private:
  std::vector<ControllerInfo> laws_;
};

/// The process's registry, the shipped laws already in it. Add a law before reading files.
ControllerRegistry& controller_registry();

/// The setup of `variant` with its default settings at control period dt_s (no scenario keys);
/// throws std::invalid_argument for an unknown name.
LawSetup default_law_setup(const std::string& variant, double dt_s);

}  // namespace ftcmc::control
