#pragma once
// Aerosonde 6-DoF plant: pure functions of (params, state, controls, environment).
#include <Eigen/Core>

#include "model/aircraft.h"
#include "model/state.h"

namespace ftcmc::model {

/// Surface deflections [rad] and throttle [0, 1], as applied to the airframe.
struct Controls {
  double delta_e = 0, delta_a = 0, delta_r = 0, delta_t = 0;
};

/// What the air does to the aircraft at one instant.
struct Environment {
  Eigen::Vector3d wind_NED = Eigen::Vector3d::Zero();  ///< steady wind [m/s], NED
  Eigen::Vector3d gust_B = Eigen::Vector3d::Zero();    ///< gust [m/s], body axes
  double eta_ice = 0;                                  ///< icing severity [-], 0 = clean
};

struct AirData {
  double Va = 0;     ///< airspeed [m/s]
  double alpha = 0;  ///< angle of attack [rad]
  double beta = 0;   ///< sideslip [rad]
};

struct ForcesMoments {
  Eigen::Vector3d f_B = Eigen::Vector3d::Zero();  ///< total force [N], body, gravity and thrust included
  Eigen::Vector3d m_B = Eigen::Vector3d::Zero();  ///< total moment [N m], body
  AirData air;
  double thrust_N = 0;        ///< propeller thrust along body x [N]
  double prop_torque_Nm = 0;  ///< propeller torque Q_p [N m]; roll moment is l_aero - Q_p
};

/// Coefficients after icing: C (1 + eta k') per member.
AeroCoeffs iced_coefficients(const AircraftParams& p, double eta);

/// Air-relative velocity, Va, alpha, beta.
AirData air_data(const StateVec& x, const Environment& env);

/// Stall blending sigma(alpha), Beard & McLain eq. 4.10.
double stall_blend(double M, double alpha0, double alpha);
/// Lift coefficient C_L(alpha) with flat-plate blending past stall.
double lift_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha);
/// The same with sin(alpha) and cos(alpha) already known.
double lift_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha, double sa, double ca);
/// Drag coefficient C_D(alpha): quadratic (default) or linear; includes icing's added parasitic drag.
double drag_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha, double eta);

/// Propeller thrust [N] and torque [N m] at airspeed Va and throttle delta_t.
struct Propulsion {
  double thrust_N = 0, torque_Nm = 0;
};
Propulsion propulsion(const AircraftParams& p, double Va, double delta_t);

ForcesMoments forces_moments(const AircraftParams& p, const StateVec& x, const Controls& u,
                             const Environment& env);

/// Rigid-body kinematics and dynamics (Beard & McLain eq. 3.14-3.17, quaternion form).
StateVec derivatives(const AircraftParams& p, const StateVec& x, const ForcesMoments& fm);
/// The same with the inertia combinations computed once by the caller (the hot loop).
StateVec derivatives(const AircraftParams& p, const InertiaGammas& G, const StateVec& x, const ForcesMoments& fm);

/// dx/dt of the whole plant: derivatives(forces_moments), in one pass of the plant kernel.
StateVec dynamics(const AircraftParams& p, const StateVec& x, const Controls& u, const Environment& env);
/// The same with the inertia combinations given.
StateVec dynamics(const AircraftParams& p, const InertiaGammas& G, const StateVec& x, const Controls& u, const Environment& env);

/// Aerodynamic + propulsive moment, affine in the surfaces: m_B = M_a0 + M_adelta [de, da, dr].
/// Evaluated from the given coefficients (the controller passes its clean copy).
struct MomentModel {
  Eigen::Vector3d M_a0 = Eigen::Vector3d::Zero();
  Eigen::Matrix3d M_adelta = Eigen::Matrix3d::Zero();
};
MomentModel moment_model(const AircraftParams& p, const AeroCoeffs& C, const AirData& air,
                         const Eigen::Vector3d& omega_B, double delta_t);

}  // namespace ftcmc::model
