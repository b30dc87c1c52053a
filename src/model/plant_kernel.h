#pragma once
// The Aerosonde plant's arithmetic on T = double or simd::Lanes<W, Isa>: one source for the scalar
// path (model::dynamics and everything built on it) and for W runs integrated in lockstep. Each lane
// carries its own parameters (PlantLane) and environment; what must be the same across a batch
// (the drag and propulsion model) is PlantStructure. Branches on values are selects, and the
// transcendentals are vm:: kernels, so a lane's bits do not depend on W or the instruction set.
#include <array>

#include "model/aircraft.h"
#include "util/units.h"
#include "util/vmath.h"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // lanes wider than the unit's ISA go through memory: intended
#endif

namespace ftcmc::model {

/// Index of each coefficient in PlantLane::aero and ::kprime: aero_coeff_fields() order.
namespace ac {
enum : int {
  C_L_0, C_L_alpha, C_L_q, C_L_delta_e, C_D_0, C_D_alpha, C_D_q, C_D_delta_e, C_D_p, C_m_0, C_m_alpha, C_m_q,
  C_m_delta_e, C_Y_0, C_Y_beta, C_Y_p, C_Y_r, C_Y_delta_a, C_Y_delta_r, C_ell_0, C_ell_beta, C_ell_p, C_ell_r,
  C_ell_delta_a, C_ell_delta_r, C_n_0, C_n_beta, C_n_p, C_n_r, C_n_delta_a, C_n_delta_r, count
};
}

/// The models a batch shares (structural: lanes with different models do not batch).
struct PlantStructure {
  bool linear_drag = false;
  bool motor_propeller = false;
  friend bool operator==(const PlantStructure&, const PlantStructure&) = default;
};

// Every scalar parameter of a lane, listed once for the gather into lanes.
#define FTCMC_PLANT_LANE_FIELDS(X)                                                                                 \
  X(mass_kg) X(Jy) X(S_wing) X(b) X(c) X(rho) X(pi_e_AR) X(gravity) X(M) X(alpha0) X(cdp_from_cd0) X(S_prop)        \
  X(C_prop) X(k_motor) X(k_T_p) X(k_Omega) X(D_prop) X(KQ) X(R_motor) X(i0) X(V_max) X(C_Q0) X(C_Q1) X(C_Q2)       \
  X(C_T0) X(C_T1) X(C_T2) X(g1) X(g2) X(g3) X(g4) X(g5) X(g6) X(g7) X(g8)

/// One lane's aircraft: the numbers the plant reads, in T.
template <class T>
struct PlantLane {
#define FTCMC_DECLARE(f) T f;
  FTCMC_PLANT_LANE_FIELDS(FTCMC_DECLARE)
#undef FTCMC_DECLARE
  std::array<T, ac::count> aero;    ///< clean coefficients
  std::array<T, ac::count> kprime;  ///< icing factors k'
};

PlantStructure plant_structure(const AircraftParams& p);
PlantLane<double> plant_lane(const AircraftParams& p);

/// Lane i of a set of lanes takes the values of a scalar lane.
template <class L>
void put_lane(PlantLane<L>& out, int i, const PlantLane<double>& in) {
#define FTCMC_PUT(f) out.f.set(i, in.f);
  FTCMC_PLANT_LANE_FIELDS(FTCMC_PUT)
#undef FTCMC_PUT
  for (int k = 0; k < ac::count; ++k) {
    out.aero[k].set(i, in.aero[k]);
    out.kprime[k].set(i, in.kprime[k]);
  }
}

template <class T>
struct AirDataK {
  T Va, alpha, beta;
};
template <class T>
struct ControlsK {
  T delta_e, delta_a, delta_r, delta_t;
};
template <class T>
struct EnvironmentK {
  T wind_NED[3], gust_B[3], eta_ice;
};
// (model/plant.h's types, declared here: the ISA units that include this header must not see Eigen.)
struct Controls;
struct Environment;
/// The scalar API's controls and environment as one lane's.
ControlsK<double> controls_k(const Controls& u);
EnvironmentK<double> environment_k(const Environment& env);

template <class T>
struct ForcesMomentsK {
  T f_B[3], m_B[3];
  AirDataK<T> air;
  T thrust_N, prop_torque_Nm;
};
/// Below this airspeed the rate terms c q/(2Va), b p/(2Va) are dropped: they are 0/0 at rest.
inline constexpr double kMinVa = 1e-6;

/// The unit quaternion of x (x[6..9]) and the rotation body -> NED it gives, row-major.
template <class T>
void unit_quaternion_rotation(const T* x, T e[4], T R[9]) {
  const T n2 = ((x[6] * x[6] + x[7] * x[7]) + x[8] * x[8]) + x[9] * x[9];
  const T inv = T(1) / vm::select(n2 > T(0), simd::sqrt(n2), T(1));
  for (int i = 0; i < 4; ++i) e[i] = x[6 + i] * inv;
  const T e0 = e[0], e1 = e[1], e2 = e[2], e3 = e[3];
  R[0] = ((e1 * e1 + e0 * e0) - e2 * e2) - e3 * e3;
  R[1] = T(2) * (e1 * e2 - e3 * e0);
  R[2] = T(2) * (e1 * e3 + e2 * e0);
  R[3] = T(2) * (e1 * e2 + e3 * e0);
  R[4] = ((e2 * e2 + e0 * e0) - e1 * e1) - e3 * e3;
  R[5] = T(2) * (e2 * e3 - e1 * e0);
  R[6] = T(2) * (e1 * e3 - e2 * e0);
  R[7] = T(2) * (e2 * e3 + e1 * e0);
  R[8] = ((e3 * e3 + e0 * e0) - e1 * e1) - e2 * e2;
}

/// Euler angles phi, theta, psi [rad] of the quaternion q (not necessarily unit): q normalised as
/// Eigen's normalized() does it on SSE2 (the squares summed (q0^2 + q2^2) + (q1^2 + q3^2), each
/// component divided by the root), so that model::euler_from_quat, which is this kernel on one lane,
/// kept its bits when it moved here.
template <class T>
void euler_of_quaternion(const T q[4], T Phi[3]) {
  const T z = (q[0] * q[0] + q[2] * q[2]) + (q[1] * q[1] + q[3] * q[3]);
  const auto positive = z > T(0);
  const T root = vm::select(positive, simd::sqrt(z), T(1));
  const T e0 = q[0] / root, e1 = q[1] / root, e2 = q[2] / root, e3 = q[3] / root;
  Phi[0] = vm::atan2(T(2) * (e0 * e1 + e2 * e3), ((e0 * e0 + e3 * e3) - e1 * e1) - e2 * e2);
  Phi[1] = vm::asin(simd::clamp_keep_nan(T(2) * (e0 * e2 - e1 * e3), T(-1), T(1)));
  Phi[2] = vm::atan2(T(2) * (e0 * e3 + e1 * e2), ((e0 * e0 + e1 * e1) - e2 * e2) - e3 * e3);
}

/// The air-relative velocity in body axes: u v w - gust - R^T wind.
template <class T>
void air_velocity_B(const T* x, const T R[9], const EnvironmentK<T>& env, T v_air[3]) {
  const T* w = env.wind_NED;
  for (int i = 0; i < 3; ++i) v_air[i] = (x[3 + i] - env.gust_B[i]) - ((R[i] * w[0] + R[3 + i] * w[1]) + R[6 + i] * w[2]);
}

/// Va, alpha = atan2(w, u), beta = asin(v / Va) of an air-relative velocity.
template <class T>
AirDataK<T> air_data_of(const T v_air[3]) {
  AirDataK<T> a;
  a.Va = simd::sqrt((v_air[0] * v_air[0] + v_air[1] * v_air[1]) + v_air[2] * v_air[2]);
  a.alpha = vm::atan2(v_air[2], v_air[0]);
  const T ratio = simd::clamp(v_air[1] / vm::select(a.Va > T(kMinVa), a.Va, T(1)), T(-1), T(1));
  a.beta = vm::select(a.Va > T(kMinVa), vm::asin(ratio), T(0));
  return a;
}

/// Euler angles and true air data of W lanes stored structure-of-arrays (element j of lane i at
/// [j * W + i]; L = double, W = 1: one lane), as model::euler_from_state and model::air_data give them.
template <class L, int W>
void attitude_and_air_k(const double* x, const double* wind_NED, const double* gust_B, double* euler, double* air) {
  L xl[13];
  for (int j = 0; j < 13; ++j) xl[j] = simd::load_lanes<L>(x + j * W);
  EnvironmentK<L> env;
  for (int j = 0; j < 3; ++j) {
    env.wind_NED[j] = simd::load_lanes<L>(wind_NED + j * W);
    env.gust_B[j] = simd::load_lanes<L>(gust_B + j * W);
  }
  env.eta_ice = L(0.0);
  L Phi[3], e[4], R[9], v_air[3];
  euler_of_quaternion(xl + 6, Phi);
  unit_quaternion_rotation(xl, e, R);
  air_velocity_B(xl, R, env, v_air);
  const AirDataK<L> a = air_data_of(v_air);
  const L out[6] = {Phi[0], Phi[1], Phi[2], a.Va, a.alpha, a.beta};
  for (int j = 0; j < 3; ++j) simd::store_lanes(out[j], euler + j * W);
  for (int j = 0; j < 3; ++j) simd::store_lanes(out[3 + j], air + j * W);
}

/// Stall blending sigma(alpha), Beard & McLain eq. 4.10.
template <class T>
T stall_blend_k(T M, T alpha0, T alpha) {
  const T ep = vm::exp(-M * (alpha - alpha0));
  const T em = vm::exp(M * (alpha + alpha0));
  return ((T(1) + ep) + em) / ((T(1) + ep) * (T(1) + em));
}

/// The coefficient k of a lane after icing: C (1 + eta k') (exactly C when eta = 0).
template <class T>
T iced(const PlantLane<T>& p, int k, T eta) {
  return p.aero[k] * (T(1) + eta * p.kprime[k]);
}

/// Lift and drag coefficients at alpha with sin/cos of alpha known (eq. 4.9 and 4.11 of the book).
template <class T>
T lift_coefficient_k(const PlantLane<T>& p, T CL0, T CLa, T alpha, T sa, T ca) {
  const T s = stall_blend_k(p.M, p.alpha0, alpha);
  const T sgn = vm::select(alpha > T(0), T(1), vm::select(alpha < T(0), T(-1), T(0)));
  return (T(1) - s) * (CL0 + CLa * alpha) + s * (((T(2) * sgn) * sa) * sa) * ca;
}
template <class T>
T drag_coefficient_k(const PlantStructure& st, const PlantLane<T>& p, T CD0, T CDa, T CDp, T CL0, T CLa, T alpha, T eta) {
  if (st.linear_drag) return CD0 + CDa * alpha;
  // Icing scales C_D_p; where the set has no parasitic term, icing adds eta k' C_D_0 instead.
  const T C_Dp = vm::select(p.cdp_from_cd0 != T(0), (eta * p.kprime[ac::C_D_p]) * p.aero[ac::C_D_0], CDp);
  const T CL_lin = CL0 + CLa * alpha;
  return C_Dp + CL_lin * CL_lin / p.pi_e_AR;
}

/// Propeller thrust [N] and torque [N m] at airspeed Va and throttle delta_t.
template <class T>
void propulsion_k(const PlantStructure& st, const PlantLane<T>& p, T Va, T delta_t, T& thrust_N, T& torque_Nm) {
  if (!st.motor_propeller) {
    const T km = p.k_motor * delta_t;
    thrust_N = (((T(0.5) * p.rho) * p.S_prop) * p.C_prop) * (km * km - Va * Va);
    const T kO = p.k_Omega * delta_t;
    torque_Nm = (p.k_T_p * kO) * kO;
    return;
  }
  constexpr double kPi = units::kPi;
  const T D = p.D_prop, D2 = D * D, D3 = D2 * D, D4 = D3 * D, D5 = D4 * D;
  const T V_in = p.V_max * delta_t;
  const T a = ((p.rho * D5) * p.C_Q0) / T(4 * kPi * kPi);
  const T b = ((p.rho * D4) * p.C_Q1) * Va / T(2 * kPi) + (p.KQ * p.KQ) / p.R_motor;
  const T c = (((p.rho * D3) * p.C_Q2) * Va) * Va - (p.KQ * V_in) / p.R_motor + p.KQ * p.i0;
  const T disc = simd::max(b * b - (T(4) * a) * c, T(0));
  const T Omega = (-b + simd::sqrt(disc)) / (T(2) * a);  // positive root [rad/s]
  const T n = Omega / T(2 * kPi);                        // [rev/s]
  const auto turns = Omega > T(0);                       // else the motor cannot turn the propeller
  const T J = (T(2 * kPi) * Va) / vm::select(turns, Omega * D, T(1));
  const T C_T = (p.C_T2 * J) * J + p.C_T1 * J + p.C_T0;
  const T C_Q = (p.C_Q2 * J) * J + p.C_Q1 * J + p.C_Q0;
  thrust_N = vm::select(turns, (((p.rho * n) * n) * D4) * C_T, T(0));
  torque_Nm = vm::select(turns, (((p.rho * n) * n) * D5) * C_Q, T(0));
}

/// Forces and moments in body axes, gravity and thrust included (Beard & McLain ch. 4).
template <class T>
ForcesMomentsK<T> forces_moments_k(const PlantStructure& st, const PlantLane<T>& p, const T* x, const ControlsK<T>& u,
                                   const EnvironmentK<T>& env) {
  T e[4], R[9], v_air[3];
  unit_quaternion_rotation(x, e, R);
  air_velocity_B(x, R, env, v_air);
  ForcesMomentsK<T> fm;
  fm.air = air_data_of(v_air);
  const T Va = fm.air.Va, alpha = fm.air.alpha, beta = fm.air.beta, eta = env.eta_ice;
  const T pr = x[10], qr = x[11], rr = x[12];
  const auto moving = Va > T(kMinVa);
  const T two_Va = vm::select(moving, T(2) * Va, T(1));
  const T qbar = ((T(0.5) * p.rho) * Va) * Va;
  const T cq = vm::select(moving, (p.c * qr) / two_Va, T(0));
  const T bp = vm::select(moving, (p.b * pr) / two_Va, T(0));
  const T br = vm::select(moving, (p.b * rr) / two_Va, T(0));
  const T qS = qbar * p.S_wing;
  // cos and sin of alpha from the air-relative velocity: cos(atan2(w, u)) without the calls.
  const T uw = simd::sqrt(v_air[0] * v_air[0] + v_air[2] * v_air[2]);
  const auto has_uw = uw > T(0);
  const T ca = vm::select(has_uw, v_air[0] / vm::select(has_uw, uw, T(1)), T(1));
  const T sa = vm::select(has_uw, v_air[2] / vm::select(has_uw, uw, T(1)), T(0));

  const T CL0 = iced(p, ac::C_L_0, eta), CLa = iced(p, ac::C_L_alpha, eta);
  const T drag = qS * ((drag_coefficient_k(st, p, iced(p, ac::C_D_0, eta), iced(p, ac::C_D_alpha, eta),
                                           iced(p, ac::C_D_p, eta), CL0, CLa, alpha, eta) +
                        iced(p, ac::C_D_q, eta) * cq) +
                       iced(p, ac::C_D_delta_e, eta) * u.delta_e);
  const T lift = qS * ((lift_coefficient_k(p, CL0, CLa, alpha, sa, ca) + iced(p, ac::C_L_q, eta) * cq) +
                       iced(p, ac::C_L_delta_e, eta) * u.delta_e);
  const T mg = p.mass_kg * p.gravity;
  const T fg0 = mg * (T(2) * (e[1] * e[3] - e[2] * e[0]));
  const T fg1 = mg * (T(2) * (e[2] * e[3] + e[1] * e[0]));
  const T fg2 = mg * (((e[3] * e[3] + e[0] * e[0]) - e[1] * e[1]) - e[2] * e[2]);
  propulsion_k(st, p, Va, u.delta_t, fm.thrust_N, fm.prop_torque_Nm);

  const T fy = qS * (((((iced(p, ac::C_Y_0, eta) + iced(p, ac::C_Y_beta, eta) * beta) + iced(p, ac::C_Y_p, eta) * bp) +
                       iced(p, ac::C_Y_r, eta) * br) +
                      iced(p, ac::C_Y_delta_a, eta) * u.delta_a) +
                     iced(p, ac::C_Y_delta_r, eta) * u.delta_r);
  fm.f_B[0] = fg0 + ((-drag * ca + lift * sa) + fm.thrust_N);
  fm.f_B[1] = fg1 + fy;
  fm.f_B[2] = fg2 + (-drag * sa - lift * ca);
  const T l = (qS * p.b) *
              (((((iced(p, ac::C_ell_0, eta) + iced(p, ac::C_ell_beta, eta) * beta) + iced(p, ac::C_ell_p, eta) * bp) +
                 iced(p, ac::C_ell_r, eta) * br) +
                iced(p, ac::C_ell_delta_a, eta) * u.delta_a) +
               iced(p, ac::C_ell_delta_r, eta) * u.delta_r);
  const T m = (qS * p.c) * (((iced(p, ac::C_m_0, eta) + iced(p, ac::C_m_alpha, eta) * alpha) + iced(p, ac::C_m_q, eta) * cq) +
                            iced(p, ac::C_m_delta_e, eta) * u.delta_e);
  const T n = (qS * p.b) *
              (((((iced(p, ac::C_n_0, eta) + iced(p, ac::C_n_beta, eta) * beta) + iced(p, ac::C_n_p, eta) * bp) +
                 iced(p, ac::C_n_r, eta) * br) +
                iced(p, ac::C_n_delta_a, eta) * u.delta_a) +
               iced(p, ac::C_n_delta_r, eta) * u.delta_r);
  fm.m_B[0] = l - fm.prop_torque_Nm;
  fm.m_B[1] = m;
  fm.m_B[2] = n;
  return fm;
}

/// Rigid-body kinematics and dynamics (Beard & McLain eq. 3.14-3.17, quaternion form).
template <class T>
void derivatives_k(const PlantLane<T>& p, const T* x, const T f[3], const T mo[3], T* xd) {
  T e[4], R[9];
  unit_quaternion_rotation(x, e, R);
  const T u = x[3], v = x[4], w = x[5];
  const T pr = x[10], q = x[11], r = x[12];
  const T qe0 = x[6], qe1 = x[7], qe2 = x[8], qe3 = x[9];
  for (int i = 0; i < 3; ++i) xd[i] = (R[3 * i] * u + R[3 * i + 1] * v) + R[3 * i + 2] * w;
  xd[3] = (r * v - q * w) + f[0] / p.mass_kg;
  xd[4] = (pr * w - r * u) + f[1] / p.mass_kg;
  xd[5] = (q * u - pr * v) + f[2] / p.mass_kg;
  xd[6] = T(0.5) * ((-pr * qe1 - q * qe2) - r * qe3);
  xd[7] = T(0.5) * ((pr * qe0 + r * qe2) - q * qe3);
  xd[8] = T(0.5) * ((q * qe0 - r * qe1) + pr * qe3);
  xd[9] = T(0.5) * ((r * qe0 + q * qe1) - pr * qe2);
  xd[10] = (((p.g1 * pr) * q - (p.g2 * q) * r) + p.g3 * mo[0]) + p.g4 * mo[2];
  xd[11] = ((p.g5 * pr) * r - p.g6 * (pr * pr - r * r)) + mo[1] / p.Jy;
  xd[12] = (((p.g7 * pr) * q - (p.g1 * q) * r) + p.g4 * mo[0]) + p.g8 * mo[2];
}

/// dx/dt of the whole plant.
template <class T>
void dynamics_k(const PlantStructure& st, const PlantLane<T>& p, const T* x, const ControlsK<T>& u, const EnvironmentK<T>& env,
                T* xd) {
  const ForcesMomentsK<T> fm = forces_moments_k(st, p, x, u, env);
  derivatives_k(p, x, fm.f_B, fm.m_B, xd);
}

/// Icing severity eta(t) of a lane: 0 before onset, a linear ramp over transient_s, then held
/// (IcingSchedule::eta, the same arithmetic).
template <class T>
struct IcingK {
  T onset_s, transient_s, eta_final;
  T eta(T t) const {
    const T ramp = (eta_final * (t - onset_s)) / vm::select(transient_s > T(0), transient_s, T(1));
    T y = vm::select((transient_s <= T(0)) | (t >= onset_s + transient_s), eta_final, ramp);
    return vm::select((eta_final == T(0)) | (t <= onset_s), T(0), y);
  }
};

/// Classic RK4 over [t0, t0 + n h] with the controls held, then the quaternion renormalised; t0 per
/// lane (each lane keeps its own time).
template <class T>
void rk4_advance_k(const PlantStructure& st, const PlantLane<T>& p, const IcingK<T>& icing, EnvironmentK<T> env,
                   const ControlsK<T>& u, T t0, T h, int n, T* x) {
  T k1[13], k2[13], k3[13], k4[13], xt[13];
  const T half_h = T(0.5) * h, sixth_h = h / T(6);
  for (int i = 0; i < n; ++i) {
    const T t = t0 + T(static_cast<double>(i)) * h;
    env.eta_ice = icing.eta(t);
    dynamics_k(st, p, x, u, env, k1);
    for (int j = 0; j < 13; ++j) xt[j] = x[j] + half_h * k1[j];
    env.eta_ice = icing.eta(t + half_h);
    dynamics_k(st, p, xt, u, env, k2);
    for (int j = 0; j < 13; ++j) xt[j] = x[j] + half_h * k2[j];
    dynamics_k(st, p, xt, u, env, k3);
    for (int j = 0; j < 13; ++j) xt[j] = x[j] + h * k3[j];
    env.eta_ice = icing.eta(t + h);
    dynamics_k(st, p, xt, u, env, k4);
    for (int j = 0; j < 13; ++j) x[j] = x[j] + sixth_h * (((k1[j] + T(2) * k2[j]) + T(2) * k3[j]) + k4[j]);
  }
  const T n2 = ((x[6] * x[6] + x[7] * x[7]) + x[8] * x[8]) + x[9] * x[9];
  const T inv = T(1) / vm::select(n2 > T(0), simd::sqrt(n2), T(1));
  for (int j = 6; j < 10; ++j) x[j] = x[j] * inv;
}

}  // namespace ftcmc::model

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
