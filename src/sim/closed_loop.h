#pragma once
// The closed loop at a fixed control rate (zero-order hold on the commands): sensors -> reference
// -> the control law (control::Controller, chosen by name) -> actuator faults -> servos -> plant
// integrated over the period. Pure: no I/O, all randomness from the seeds.
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "control/controller.h"
#include "control/reference.h"
#include "faults/faults.h"
#include "model/atmosphere.h"
#include "model/icing.h"
#include "observer/ndo_design.h"
#include "sensors/sensors.h"
#include "sim/integrator.h"
#include "sim/monitor.h"
#include "sim/timeseries.h"
#include "trim/trim.h"

namespace ftcmc::sim {

/// The law of a run: its name, and every registered law as the scenario file configured it (its
/// settings read from the file, inside its factory), by name; a law missing here flies with its
/// registered defaults.
struct LawChoice {
  std::string variant = "ndi_rbf_ndo";  ///< a registered controller name
  std::map<std::string, control::LawSetup> configured;
};

/// What a run keeps of its history: every log_rate sample, the whole run thinned to at most
/// log_max_samples samples (for long runs), or nothing (the metrics come from the monitors anyway).
enum class LogMode { Full, Bounded, None };

struct Scenario {
  model::AircraftParams aircraft;  ///< the true aircraft; the controller uses its clean copy
  trim::TrimRequest trim;          ///< initial trim (Va, gamma, altitude)
  double duration_s = 60;
  double control_rate_hz = 200;
  int plant_steps_per_period = 1;  ///< RK4/ARKODE-fixed steps inside each control period
  IntegratorKind integrator = IntegratorKind::Rk4;
  double log_rate_hz = 200;
  LogMode log_mode = LogMode::Full;
  long log_max_samples = 100000;  ///< Bounded mode
  control::ReferenceParams reference;
  faults::FaultSet faults;
  model::IcingSchedule icing;
  /// The scale applied to the k' table (aircraft.icing_kprime holds it applied): recorded so that
  /// the icing severity eta x scale can be held against the model's data range.
  double kprime_scale = 1;
  sensors::SensorParams sensors;
  LawChoice controller;
  Eigen::Vector3d wind_NED = Eigen::Vector3d::Zero();
  bool gusts = false;
  model::DrydenParams dryden;
  std::uint64_t seed = 1;
  std::uint64_t run_index = 0;
  FailureCriteria failure;
};

/// What the loop saw at each control step, to time the law and the plant apart (ftcmc bench).
struct StepTrace {
  std::vector<sensors::Measurements> meas;
  std::vector<control::AttitudeReference> ref;
  std::vector<model::StateVec> x;          ///< plant state at t_k
  std::vector<model::Controls> applied;    ///< servo positions held over [t_k, t_k+1]
};

struct RunOptions {
  StepTrace* trace = nullptr;                       ///< filled when given (allocates: not for campaigns)
  bool log = true;                                  ///< keep the time history
  bool stop_on_failure = true;                      ///< end the run when a criterion trips
  /// The instruction set the run's own vector kernels may use (the sensors' noise blocks): the
  /// same bits with every one; a campaign passes its --simd.
  model::SimdIsa simd = model::best_simd_isa();
};

struct ClosedLoopResult {
  TimeSeries series;        ///< empty unless RunOptions::log
  bool finite = true;
  double t_end_s = 0;
  trim::TrimResult trim;
  std::optional<observer::NdoDesign> ndo;  ///< the law's NDO (Controller::ndo_design), if it has one
  RunStatus status = RunStatus::Ok;
  double t_fail_s = 0;      ///< NaN when ok
  std::string reason;
  RunMetricsOnline metrics;
};

/// What the loop saw and did at one control step: what its observers (the monitor, the history, a
/// trace) are fed, one view for all. Valid during the step only.
struct StepView {
  double t = 0;
  const model::StateVec* x = nullptr;           ///< plant state at t
  const model::EulerStateVec* xe = nullptr;     ///< the same in Euler form
  model::AirData air;                           ///< true air data
  const sensors::Measurements* meas = nullptr;  ///< what the law saw
  const control::AttitudeReference* ref = nullptr;
  Eigen::Vector3d delta_cmd = Eigen::Vector3d::Zero();    ///< the law's surface commands, clamped to the limits [rad]
  double delta_t_cmd = 0;                                 ///< its throttle command, clamped to [0, 1]
  Eigen::Vector3d delta_unsat = Eigen::Vector3d::Zero();  ///< before the law's own saturation [rad]
  Eigen::Vector3d delta_limit = Eigen::Vector3d::Zero();  ///< the surfaces' limits [rad]
  Eigen::Vector3d fa_est = Eigen::Vector3d::Zero(), fs_est = Eigen::Vector3d::Zero();  ///< the law's estimates (NaN: none)
  const model::Controls* applied = nullptr;     ///< the servo positions held over [t, t + Ts]
  Eigen::Vector3d fa_true = Eigen::Vector3d::Zero();  ///< true actuator faults: applied - commanded [rad]
  Eigen::Vector3d fs_true = Eigen::Vector3d::Zero();  ///< true gyro faults [rad/s]
  double eta_ice = 0;
};

/// One channel of a run's history, defined once: its name, units, long name and what it logs.
struct ChannelDef {
  const char* name;
  const char* units;
  const char* long_name;
  double (*value)(const StepView& v);
};
/// Every channel, in the order of the history's columns (and of a file's /timeseries).
const std::vector<ChannelDef>& channel_defs();
const std::vector<Channel>& closed_loop_channels();

/// Control steps between two logged samples, and the samples a logged run keeps (0 for LogMode::None):
/// the loop and the up-front size checks use the same numbers.
long log_every_steps(const Scenario& s);
long history_samples(const Scenario& s);

/// Whether the scenario's law holds a per-process resource for a run's whole flight
/// (control::LawSetup::exclusive): such runs fly one at a time per thread, never in lanes.
bool law_is_exclusive(const Scenario& s);

/// The law of a run of s, as the loop builds it; s and trim must outlive it.
std::unique_ptr<control::Controller> make_controller(const Scenario& s, const trim::TrimResult& trim);
/// What the scenario's law records of what it loaded (an FMU's name, GUID, tool, SHA-256), as a
/// result file's root attributes.
std::vector<std::pair<std::string, std::string>> law_provenance(const Scenario& s);

/// The closed loop of one run as an object: set up once, then a step per control period reading
/// sensors -> law -> actuator faults -> servos -> observers (monitor, history, trace) -> plant,
/// then finish(). simulate_closed_loop is this loop run to its end.
class ClosedLoop {
 public:
  /// Trims, builds the law, the sensors, the reference and the integrator. Throws SolveError if the
  /// trim or the law's design (its NDO) fails. s and res must outlive the loop.
  ClosedLoop(const Scenario& s, const RunOptions& opt, ClosedLoopResult& res);
  ~ClosedLoop();
  ClosedLoop(const ClosedLoop&) = delete;
  ClosedLoop& operator=(const ClosedLoop&) = delete;
  /// One control period. False once the run has ended: its last step, a tripped criterion (with
  /// stop_on_failure), a non-finite state, or the wall-time limit.
  bool step();

  /// step() in two halves around the plant, for a lockstep batch that integrates the plants of
  /// several runs at once: begin_step() (false: the run has ended), then the caller advances
  /// plant_io().x over [t, t + Ts] with u and env held exactly as the RK4 kernel does here, then
  /// end_step() (false: the run has ended). The same bits as step().
  bool begin_step();
  bool end_step();
  /// begin_step() in its three parts, for a batch that steps the laws of its lanes together
  /// (control::LawLanes): sense() (false: the run has ended), the law's step on law_input() (valid
  /// until act), then act() with its output (false: the run has ended). The same bits as begin_step.
  bool sense();
  control::Controller& law();
  control::ControllerInput law_input() const;
  bool act(const control::ControllerOutput& u);
  struct PlantIO {
    double t;                          ///< the step's time [s]
    model::StateVec* x;                ///< the plant state, advanced in place
    const model::Controls* u;          ///< the servo positions held over the period
    const model::Environment* env;     ///< steady wind and the period's gust (eta from the schedule)
  };
  PlantIO plant_io();
  /// The Euler angles [rad] and true air data of plant_io().x after the batch advanced it, as the
  /// batch computed them in its lanes (model::PlantBatch::attitude_and_air, the same bits): the next
  /// begin_step uses them instead of computing them again.
  void set_next_attitude_and_air(const Eigen::Vector3d& Phi, const model::AirData& air);
  /// Whether the run's plant is the fixed-step RK4 a batch integrates (other integrators fly alone).
  bool lockstep_capable() const;
  /// In a lockstep batch the run's flight time (its wall-time limit, its wall_time metric) is the
  /// share of the batch's periods the batch accounts to it, not the time since it started, which
  /// runs on while the other lanes step.
  void share_clock();
  void account_flight_time(double seconds);
  /// The result's status, reason, metrics and end time (once, after the last step).
  void finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Runs one scenario. Throws SolveError before the run if the trim or the law's design (its NDO) fails. A run that
/// trips a failure criterion, goes non-finite or exceeds its wall-time limit ends early with its
/// status; that is a result, not an error.
ClosedLoopResult simulate_closed_loop(const Scenario& s, const RunOptions& opt = {});
/// The same into a result reused across runs (a thread's workspace): its history keeps its memory.
void simulate_closed_loop(const Scenario& s, const RunOptions& opt, ClosedLoopResult& res);

}  // namespace ftcmc::sim
