#include "model/plant.h"

#include <algorithm>
#include <cmath>
#include "util/units.h"

namespace ftcmc::model {

namespace {
using units::kPi;
// Below this airspeed the rate terms c q/(2Va), b p/(2Va) are dropped: they are 0/0 at rest.
constexpr double kMinVa = 1e-6;

double sign(double v) { return (v > 0) - (v < 0); }
}  // namespace

AeroCoeffs iced_coefficients(const AircraftParams& p, double eta) {
  AeroCoeffs C = p.aero;
  if (eta == 0) return C;
  for (const auto& f : aero_coeff_fields()) C.*f.member *= 1.0 + eta * (p.icing_kprime.*f.member);
  return C;
}

AirData air_data(const StateVec& x, const Environment& env) {
  Eigen::Vector3d v_air_B = x.segment<3>(idx::u) - env.gust_B;
  if (!env.wind_NED.isZero(0.0)) {  // the rotation only matters when there is steady wind
    const Eigen::Matrix3d R = rotation_body_to_ned(Eigen::Vector4d(x.segment<4>(idx::e0)));
    v_air_B -= R.transpose() * env.wind_NED;
  }
  AirData a;
  a.Va = v_air_B.norm();
  a.alpha = std::atan2(v_air_B[2], v_air_B[0]);
  a.beta = a.Va > kMinVa ? std::asin(std::clamp(v_air_B[1] / a.Va, -1.0, 1.0)) : 0.0;
  return a;
}

double stall_blend(double M, double alpha0, double alpha) {
  const double ep = std::exp(-M * (alpha - alpha0));
  const double em = std::exp(M * (alpha + alpha0));
  return (1 + ep + em) / ((1 + ep) * (1 + em));
}

double lift_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha) {
  return lift_coefficient_alpha(p, C, alpha, std::sin(alpha), std::cos(alpha));
}

double lift_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha, double sa, double ca) {
  const double s = stall_blend(p.M, p.alpha0, alpha);
  return (1 - s) * (C.C_L_0 + C.C_L_alpha * alpha) + s * 2 * sign(alpha) * sa * sa * ca;
}

double drag_coefficient_alpha(const AircraftParams& p, const AeroCoeffs& C, double alpha, double eta) {
  if (p.drag == DragModel::Linear) return C.C_D_0 + C.C_D_alpha * alpha;
  // Icing scales C_D_p; where the set has no parasitic term, icing adds eta k' C_D_0 instead.
  double C_Dp = C.C_D_p;
  if (p.aero.C_D_p == 0) C_Dp = eta * p.icing_kprime.C_D_p * p.aero.C_D_0;
  const double CL_lin = C.C_L_0 + C.C_L_alpha * alpha;
  return C_Dp + CL_lin * CL_lin / (kPi * p.e * p.aspect_ratio());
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
  ForcesMoments fm;
  fm.air = air_data(x, env);
  const double Va = fm.air.Va, alpha = fm.air.alpha, beta = fm.air.beta;
  AeroCoeffs iced;
  if (env.eta_ice != 0) iced = iced_coefficients(p, env.eta_ice);
  const AeroCoeffs& C = env.eta_ice != 0 ? iced : p.aero;  // no copy when clean
  const double pr = x[idx::p], qr = x[idx::q], rr = x[idx::r];

  const double qbar = 0.5 * p.rho * Va * Va;
  const double cq = Va > kMinVa ? p.c * qr / (2 * Va) : 0.0;
  const double bp = Va > kMinVa ? p.b * pr / (2 * Va) : 0.0;
  const double br = Va > kMinVa ? p.b * rr / (2 * Va) : 0.0;


  const double drag = qbar * p.S_wing * (drag_coefficient_alpha(p, C, alpha, env.eta_ice) +
                                         C.C_D_q * cq + C.C_D_delta_e * u.delta_e);
  // cos and sin of alpha from the air-relative velocity: the same values as cos(atan2(w, u)), without
  // the transcendental calls (this runs at every integrator stage).
  double ca = 1, sa = 0;
  {
    const Eigen::Vector3d v_air = x.segment<3>(idx::u) - env.gust_B;
    const double uw = std::sqrt(v_air[0] * v_air[0] + v_air[2] * v_air[2]);
    if (env.wind_NED.isZero(0.0) && uw > 0) {
      ca = v_air[0] / uw;
      sa = v_air[2] / uw;
    } else {
      ca = std::cos(alpha);
      sa = std::sin(alpha);
    }
  }
  const double lift = qbar * p.S_wing *
                      (lift_coefficient_alpha(p, C, alpha, sa, ca) + C.C_L_q * cq + C.C_L_delta_e * u.delta_e);

  const Eigen::Vector4d e = x.segment<4>(idx::e0).normalized();
  const double mg = p.mass_kg * p.gravity;
  const Eigen::Vector3d f_grav_B(mg * 2 * (e[1] * e[3] - e[2] * e[0]), mg * 2 * (e[2] * e[3] + e[1] * e[0]),
                                 mg * (e[3] * e[3] + e[0] * e[0] - e[1] * e[1] - e[2] * e[2]));

  const Propulsion prop = propulsion(p, Va, u.delta_t);
  fm.thrust_N = prop.thrust_N;
  fm.prop_torque_Nm = prop.torque_Nm;

  const double fy_aero = qbar * p.S_wing *
                         (C.C_Y_0 + C.C_Y_beta * beta + C.C_Y_p * bp + C.C_Y_r * br +
                          C.C_Y_delta_a * u.delta_a + C.C_Y_delta_r * u.delta_r);
  fm.f_B = f_grav_B + Eigen::Vector3d(-drag * ca + lift * sa + prop.thrust_N, fy_aero, -drag * sa - lift * ca);

  const double l = qbar * p.S_wing * p.b *
                   (C.C_ell_0 + C.C_ell_beta * beta + C.C_ell_p * bp + C.C_ell_r * br +
                    C.C_ell_delta_a * u.delta_a + C.C_ell_delta_r * u.delta_r);
  const double m = qbar * p.S_wing * p.c *
                   (C.C_m_0 + C.C_m_alpha * alpha + C.C_m_q * cq + C.C_m_delta_e * u.delta_e);
  const double n = qbar * p.S_wing * p.b *
                   (C.C_n_0 + C.C_n_beta * beta + C.C_n_p * bp + C.C_n_r * br + C.C_n_delta_a * u.delta_a +
                    C.C_n_delta_r * u.delta_r);
  fm.m_B = Eigen::Vector3d(l - prop.torque_Nm, m, n);
  return fm;
}

StateVec derivatives(const AircraftParams& p, const StateVec& x, const ForcesMoments& fm) {
  return derivatives(p, inertia_gammas(p), x, fm);
}

StateVec derivatives(const AircraftParams& p, const InertiaGammas& G, const StateVec& x, const ForcesMoments& fm) {
  const Eigen::Vector4d e = x.segment<4>(idx::e0);
  const Eigen::Matrix3d R = rotation_body_to_ned(e);
  const double u = x[idx::u], v = x[idx::v], w = x[idx::w];
  const double pr = x[idx::p], q = x[idx::q], r = x[idx::r];
  const Eigen::Vector3d& f = fm.f_B;
  const Eigen::Vector3d& mo = fm.m_B;

  StateVec xd;
  xd.segment<3>(idx::pn) = R * x.segment<3>(idx::u);
  xd[idx::u] = r * v - q * w + f[0] / p.mass_kg;
  xd[idx::v] = pr * w - r * u + f[1] / p.mass_kg;
  xd[idx::w] = q * u - pr * v + f[2] / p.mass_kg;
  xd[idx::e0] = 0.5 * (-pr * e[1] - q * e[2] - r * e[3]);
  xd[idx::e1] = 0.5 * (pr * e[0] + r * e[2] - q * e[3]);
  xd[idx::e2] = 0.5 * (q * e[0] - r * e[1] + pr * e[3]);
  xd[idx::e3] = 0.5 * (r * e[0] + q * e[1] - pr * e[2]);
  xd[idx::p] = G.g[1] * pr * q - G.g[2] * q * r + G.g[3] * mo[0] + G.g[4] * mo[2];
  xd[idx::q] = G.g[5] * pr * r - G.g[6] * (pr * pr - r * r) + mo[1] / p.Jy;
  xd[idx::r] = G.g[7] * pr * q - G.g[1] * q * r + G.g[4] * mo[0] + G.g[8] * mo[2];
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
