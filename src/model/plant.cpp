#include "model/plant.h"

#include "model/plant_kernel.h"

#include <algorithm>
#include <cmath>
#include "util/units.h"

namespace ftcmc::model {

namespace {
using units::kPi;

void set_inertia_gammas(PlantLane<double>& L, const InertiaGammas& G) {
  L.g1 = G.g[1];
  L.g2 = G.g[2];
  L.g3 = G.g[3];
  L.g4 = G.g[4];
  L.g5 = G.g[5];
  L.g6 = G.g[6];
  L.g7 = G.g[7];
  L.g8 = G.g[8];
}
}  // namespace

AeroCoeffs iced_coefficients(const AircraftParams& p, double eta) {
  AeroCoeffs C = p.aero;
  if (eta == 0) return C;
  for (const auto& f : aero_coeff_fields()) C.*f.member *= 1.0 + eta * (p.icing_kprime.*f.member);
  return C;
}

PlantStructure plant_structure(const AircraftParams& p) {
  return {p.drag == DragModel::Linear, p.propulsion == PropulsionModel::MotorProp};
}

PlantLane<double> plant_lane(const AircraftParams& p) {
  PlantLane<double> L{};
  L.mass_kg = p.mass_kg;
  L.Jy = p.Jy;
  L.S_wing = p.S_wing;
  L.b = p.b;
  L.c = p.c;
  L.rho = p.rho;
  L.pi_e_AR = kPi * p.e * p.aspect_ratio();
  L.gravity = p.gravity;
  L.M = p.M;
  L.alpha0 = p.alpha0;
  L.cdp_from_cd0 = p.aero.C_D_p == 0 ? 1.0 : 0.0;
  L.S_prop = p.simple.S_prop;
  L.C_prop = p.simple.C_prop;
  L.k_motor = p.simple.k_motor;
  L.k_T_p = p.simple.k_T_p;
  L.k_Omega = p.simple.k_Omega;
  L.D_prop = p.motor.D_prop;
  L.KQ = p.motor.KQ;
  L.R_motor = p.motor.R_motor;
  L.i0 = p.motor.i0;
  L.V_max = p.motor.V_max;
  L.C_Q0 = p.motor.C_Q0;
  L.C_Q1 = p.motor.C_Q1;
  L.C_Q2 = p.motor.C_Q2;
  L.C_T0 = p.motor.C_T0;
  L.C_T1 = p.motor.C_T1;
  L.C_T2 = p.motor.C_T2;
  set_inertia_gammas(L, inertia_gammas(p));
  const auto& fields = aero_coeff_fields();
  for (int k = 0; k < ac::count; ++k) {
    L.aero[k] = p.aero.*fields[k].member;
    L.kprime[k] = p.icing_kprime.*fields[k].member;
  }
  return L;
}

ControlsK<double> controls_k(const Controls& u) { return {u.delta_e, u.delta_a, u.delta_r, u.delta_t}; }

EnvironmentK<double> environment_k(const Environment& env) {
  return {{env.wind_NED[0], env.wind_NED[1], env.wind_NED[2]}, {env.gust_B[0], env.gust_B[1], env.gust_B[2]}, env.eta_ice};
}

AirData air_data(const StateVec& x, const Environment& env) {
  double e[4], R[9], v_air[3];
  unit_quaternion_rotation(x.data(), e, R);
  air_velocity_B(x.data(), R, environment_k(env), v_air);
  const AirDataK<double> a = air_data_of(v_air);
  return {a.Va, a.alpha, a.beta};
}

double stall_blend(double M, double alpha0, double alpha) { return stall_blend_k(M, alpha0, alpha); }

double lift_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha) {
  double sa, ca;
  vm::sincos(alpha, sa, ca);
  return lift_coefficient_alpha(p, C, alpha, sa, ca);
}

double lift_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha, double sa, double ca) {
  PlantLane<double> L{};
  L.M = p.M;
  L.alpha0 = p.alpha0;
  return lift_coefficient_k(L, C.C_L_0, C.C_L_alpha, alpha, sa, ca);
}

double drag_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha, double eta) {
  const PlantLane<double> L = plant_lane(p);
  return drag_coefficient_k(plant_structure(p), L, C.C_D_0, C.C_D_alpha, C.C_D_p, C.C_L_0, C.C_L_alpha, alpha, eta);
}

Propulsion propulsion(const AircraftParams& p, double Va, double delta_t) {
  Propulsion out;
  if (p.propulsion == PropulsionModel::Simple) {
    const auto& s = p.simple;
    const double km = s.k_motor * delta_t;
    out.thrust_N = 0.5 * p.rho * s.S_prop * s.C_prop * (km * km - Va * Va);
    const double kO = s.k_Omega * delta_t;
    out.torque_Nm = s.k_T_p * kO * kO;
    return out;
  }
  const auto& m = p.motor;
  const double D = m.D_prop, D2 = D * D, D3 = D2 * D, D4 = D3 * D, D5 = D4 * D;
  const double V_in = m.V_max * delta_t;
  const double a = p.rho * D5 * m.C_Q0 / (4 * kPi * kPi);
  const double b = p.rho * D4 * m.C_Q1 * Va / (2 * kPi) + m.KQ * m.KQ / m.R_motor;
  const double c = p.rho * D3 * m.C_Q2 * Va * Va - m.KQ * V_in / m.R_motor + m.KQ * m.i0;
  const double disc = std::max(b * b - 4 * a * c, 0.0);
  const double Omega = (-b + std::sqrt(disc)) / (2 * a);  // positive root [rad/s]
  const double n = Omega / (2 * kPi);                     // [rev/s]
  if (!(Omega > 0)) return out;  // motor cannot turn the propeller: no thrust, no torque
  const double J = 2 * kPi * Va / (Omega * D);
  const double C_T = m.C_T2 * J * J + m.C_T1 * J + m.C_T0;
  const double C_Q = m.C_Q2 * J * J + m.C_Q1 * J + m.C_Q0;
  out.thrust_N = p.rho * n * n * D4 * C_T;
  out.torque_Nm = p.rho * n * n * D5 * C_Q;
  return out;
}

ForcesMoments forces_moments(const AircraftParams& p, const StateVec& x, const Controls& u,
                             const Environment& env) {
  const ForcesMomentsK<double> k = forces_moments_k(plant_structure(p), plant_lane(p), x.data(), controls_k(u), environment_k(env));
  ForcesMoments fm;
  fm.f_B = Eigen::Vector3d(k.f_B[0], k.f_B[1], k.f_B[2]);
  fm.m_B = Eigen::Vector3d(k.m_B[0], k.m_B[1], k.m_B[2]);
  fm.air = {k.air.Va, k.air.alpha, k.air.beta};
  fm.thrust_N = k.thrust_N;
  fm.prop_torque_Nm = k.prop_torque_Nm;
  return fm;
}

StateVec derivatives(const AircraftParams& p, const StateVec& x, const ForcesMoments& fm) {
  return derivatives(p, inertia_gammas(p), x, fm);
}

StateVec derivatives(const AircraftParams& p, const InertiaGammas& G, const StateVec& x, const ForcesMoments& fm) {
  PlantLane<double> L{};
  L.mass_kg = p.mass_kg;
  L.Jy = p.Jy;
  set_inertia_gammas(L, G);
  StateVec xd;
  derivatives_k(L, x.data(), fm.f_B.data(), fm.m_B.data(), xd.data());
  return xd;
}

StateVec dynamics(const AircraftParams& p, const StateVec& x, const Controls& u, const Environment& env) {
  StateVec xd;
  dynamics_k(plant_structure(p), plant_lane(p), x.data(), controls_k(u), environment_k(env), xd.data());
  return xd;
}

StateVec dynamics(const AircraftParams& p, const InertiaGammas& G, const StateVec& x, const Controls& u, const Environment& env) {
  PlantLane<double> L = plant_lane(p);
  set_inertia_gammas(L, G);
  StateVec xd;
  dynamics_k(plant_structure(p), L, x.data(), controls_k(u), environment_k(env), xd.data());
  return xd;
}

MomentModel moment_model(const AircraftParams& p, const AeroCoeffs& C, const AirData& air,
                         const Eigen::Vector3d& omega_B, double delta_t) {
  const double Va = air.Va;
  const double qbar = 0.5 * p.rho * Va * Va;
  const double cq = Va > kMinVa ? p.c * omega_B[1] / (2 * Va) : 0.0;
  const double bp = Va > kMinVa ? p.b * omega_B[0] / (2 * Va) : 0.0;
  const double br = Va > kMinVa ? p.b * omega_B[2] / (2 * Va) : 0.0;
  const double qSb = qbar * p.S_wing * p.b, qSc = qbar * p.S_wing * p.c;
  MomentModel mm;
  mm.M_a0 << qSb * (C.C_ell_0 + C.C_ell_beta * air.beta + C.C_ell_p * bp + C.C_ell_r * br) -
                 propulsion(p, Va, delta_t).torque_Nm,
      qSc * (C.C_m_0 + C.C_m_alpha * air.alpha + C.C_m_q * cq),
      qSb * (C.C_n_0 + C.C_n_beta * air.beta + C.C_n_p * bp + C.C_n_r * br);
  mm.M_adelta << 0, qSb * C.C_ell_delta_a, qSb * C.C_ell_delta_r,  //
      qSc * C.C_m_delta_e, 0, 0,                                  //
      0, qSb * C.C_n_delta_a, qSb * C.C_n_delta_r;
  return mm;
}

}  // namespace ftcmc::model
