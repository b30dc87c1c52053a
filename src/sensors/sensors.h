#pragma once
// Sensors: gyros (white noise of given spectral density + constant bias + fault f_s), an AHRS giving
// Euler angles with noise, airspeed from pitot differential pressure with noise (and pitot icing),
// and air-data vanes for alpha and beta. Noise comes from seeded streams; noise that is off is 0.
#include <Eigen/Core>

#include "faults/faults.h"
#include "model/plant.h"
#include "sensors/normal_stream.h"

namespace ftcmc::sensors {

struct SensorParams {
  bool noise = true;                                   ///< false: every noise term is exactly zero
  double gyro_noise_density_rad_s_rthz = 1.604e-4;     ///< 0.0092 deg/s/sqrt(Hz): 0.13 deg/s per sample at 200 Hz
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();  ///< constant bias, p q r
  double attitude_noise_rad = 1.745e-3;                ///< AHRS, 0.1 deg per sample
  double pitot_noise_pa = 2.0;                         ///< differential pressure, per sample
  double airdata_angle_noise_rad = 1.745e-3;           ///< alpha/beta vanes, 0.1 deg per sample
};

struct Measurements {
  Eigen::Vector3d omega_m = Eigen::Vector3d::Zero();  ///< gyro [rad/s], body
  Eigen::Vector3d Phi_m = Eigen::Vector3d::Zero();    ///< phi, theta, psi [rad]
  double Va_m = 0;                                    ///< airspeed from the pitot [m/s]
  double alpha_m = 0, beta_m = 0;                     ///< vanes [rad]
};

/// Per-run sensor state: the noise streams and the pitot's trapped pressure.
class SensorSuite {
 public:
  /// `isa`: the instruction set that draws the noise (the same values with every one).
  SensorSuite(const SensorParams& p, double rho, double gravity, std::uint64_t seed, std::uint64_t run,
              model::SimdIsa isa = model::best_simd_isa());
  /// Samples every sensor at time t, for sample period dt (noise sigma = density / sqrt(dt)).
  Measurements sample(double t, double dt, const model::StateVec& x, const model::AirData& air,
                      const faults::FaultSet& f);
  /// The same, with the true Euler angles already computed by the caller.
  Measurements sample(double t, double dt, const model::StateVec& x, const Eigen::Vector3d& Phi,
                      const model::AirData& air, const faults::FaultSet& f);

 private:
  SensorParams p_;
  double rho_, gravity_;  // [kg/m^3], [m/s^2]: the aircraft's, for the frozen pitot's static head
  NormalStream gyro_rng_, att_rng_, pitot_rng_, air_rng_;
  bool pitot_latched_ = false;
  double pitot_dp0_ = 0, pitot_h0_ = 0;
};

}  // namespace ftcmc::sensors
