#pragma once
// Open-loop simulation: the plant driven by a table of controls held between rows.
#include <cstdint>
#include <vector>

#include "model/atmosphere.h"
#include "model/icing.h"
#include "model/plant.h"
#include "sim/integrator.h"
#include "sim/timeseries.h"

namespace ftcmc::sim {

/// Controls against time, held from each row to the next (zero-order hold); the first row also holds
/// before its time.
struct InputTable {
  std::vector<double> t_s;
  std::vector<model::Controls> u;
  const model::Controls& at(double t) const;
};

enum class ActuatorMode {
  Ideal,  ///< the table gives the applied deflections (clamped to the limits)
  Servo   ///< the table gives commands to the servo model
};

struct OpenLoopOptions {
  double duration_s = 10;
  double dt_s = 0.005;  ///< sample / hold period; RK4 and fixed ARKODE step at most this
  IntegratorKind integrator = IntegratorKind::Rk4;
  ActuatorMode actuators = ActuatorMode::Ideal;
  Eigen::Vector3d wind_NED = Eigen::Vector3d::Zero();  ///< steady wind [m/s]
  bool gusts = false;
  model::DrydenParams dryden;
  std::uint64_t seed = 1;  ///< gust stream seed
  model::IcingSchedule icing;
};

struct OpenLoopResult {
  TimeSeries series;
  bool finite = true;  ///< false if the state went non-finite; series ends at the last finite sample
  double t_end_s = 0;
};

/// The channels written by simulate: time, the Euler-form state, air data, applied controls, h, eta.
std::vector<Channel> open_loop_channels();

OpenLoopResult simulate_open_loop(const model::AircraftParams& p, const model::StateVec& x0,
                                  const InputTable& inputs, const OpenLoopOptions& opt);

}  // namespace ftcmc::sim
