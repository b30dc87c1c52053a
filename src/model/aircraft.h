#pragma once
// Immutable aircraft parameters (Beard & McLain, "Small Unmanned Aircraft", ch. 3-4 and app. E).
#include <array>
#include <string>

namespace ftcmc::model {

/// Non-dimensional aerodynamic coefficients; rate terms use c q/(2Va) and b p/(2Va).
/// Also used, member for member, as the icing factor table k' (C_iced = C_clean (1 + eta k')).
struct AeroCoeffs {
  double C_L_0 = 0, C_L_alpha = 0, C_L_q = 0, C_L_delta_e = 0;
  double C_D_0 = 0, C_D_alpha = 0, C_D_q = 0, C_D_delta_e = 0, C_D_p = 0;
  double C_m_0 = 0, C_m_alpha = 0, C_m_q = 0, C_m_delta_e = 0;
  double C_Y_0 = 0, C_Y_beta = 0, C_Y_p = 0, C_Y_r = 0, C_Y_delta_a = 0, C_Y_delta_r = 0;
  double C_ell_0 = 0, C_ell_beta = 0, C_ell_p = 0, C_ell_r = 0, C_ell_delta_a = 0, C_ell_delta_r = 0;
  double C_n_0 = 0, C_n_beta = 0, C_n_p = 0, C_n_r = 0, C_n_delta_a = 0, C_n_delta_r = 0;
};

/// Name/member table of AeroCoeffs, for the parameter file reader and the icing map.
struct AeroCoeffField {
  const char* name;
  double AeroCoeffs::*member;
};
const std::array<AeroCoeffField, 31>& aero_coeff_fields();

enum class DragModel { Quadratic, Linear };
enum class PropulsionModel { Simple, MotorProp };

/// Book 2012 propeller: T = 1/2 rho S_prop C_prop [(k_motor dt)^2 - Va^2], Q = k_T_p (k_Omega dt)^2.
struct SimplePropeller {
  double S_prop = 0;   ///< [m^2]
  double C_prop = 0;   ///< [-]
  double k_motor = 0;  ///< [m/s]
  double k_T_p = 0;    ///< [N m s^2/rad^2]
  double k_Omega = 0;  ///< [rad/s]
};

/// mavsim DC motor + propeller with quadratic C_T(J), C_Q(J).
struct MotorPropeller {
  double D_prop = 0;   ///< [m]
  double KV = 0;       ///< [V s/rad]
  double KQ = 0;       ///< [N m/A]
  double R_motor = 0;  ///< [Ohm]
  double i0 = 0;       ///< [A]
  double V_max = 0;    ///< [V]
  double C_Q0 = 0, C_Q1 = 0, C_Q2 = 0;
  double C_T0 = 0, C_T1 = 0, C_T2 = 0;
};

/// First-order servo with rate and position limits.
struct Servo {
  double tau_s = 0.03;             ///< time constant [s]
  double max_rad = 0.4363323129985824;  ///< position limit, +/- [rad] (25 deg)
  double max_rate_rad_s = 5.235987755982989;  ///< rate limit, +/- [rad/s] (300 deg/s)
};

struct Actuators {
  Servo elevator, aileron, rudder;
  double throttle_tau_s = 0.05;  ///< throttle lag [s]; throttle is limited to [0, 1]
};

/// Which Twin Otter k' column scales the coefficients (Bragg et al.).
enum class IcingSet { AllIce, WingIce, TailIce };

struct AircraftParams {
  std::string name;
  std::string source_path;  ///< file it was read from (for provenance in outputs)
  std::string icing_kprime_path;  ///< the k' table it was read with
  // Mass and inertia
  double mass_kg = 0;
  double Jx = 0, Jy = 0, Jz = 0, Jxz = 0;  ///< [kg m^2]
  // Geometry and environment
  double S_wing = 0;   ///< [m^2]
  double b = 0;        ///< span [m]
  double c = 0;        ///< mean chord [m]
  double rho = 0;      ///< air density [kg/m^3]
  double e = 0;        ///< Oswald efficiency [-]
  double gravity = 0;  ///< [m/s^2]
  // Aerodynamics
  AeroCoeffs aero;
  double M = 0;       ///< stall blending transition rate [-]
  double alpha0 = 0;  ///< stall blending cut-off angle [rad]
  double epsilon = 0; ///< [-] (listed with the book's set; unused by the model)
  DragModel drag = DragModel::Quadratic;
  // Propulsion
  PropulsionModel propulsion = PropulsionModel::Simple;
  SimplePropeller simple;
  MotorPropeller motor;
  // Actuators
  Actuators actuators;
  // Icing factors k' (filled from the shipped CSV); zero = unaffected.
  AeroCoeffs icing_kprime;
  IcingSet icing_set = IcingSet::AllIce;

  double aspect_ratio() const { return b * b / S_wing; }
};

/// Inertia combinations Gamma_1..8 of Beard & McLain eq. 3.13.
struct InertiaGammas {
  double g[9];  ///< g[1]..g[8]; g[0] = Gamma = Jx Jz - Jxz^2
};
InertiaGammas inertia_gammas(const AircraftParams& p);

}  // namespace ftcmc::model
