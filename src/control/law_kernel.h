#pragma once
// What the shipped laws' kernels share (control/paper_law_kernel.h, control/indi_kernel.h): their
// input and output, and the pieces of the attitude laws on T = double or simd::Lanes<W, Isa> (the
// Euler-rate matrices, the NDI outer loop, the NDO, the control effectiveness of the law's moment
// model, the airspeed hold). Like the plant kernel they see no Eigen (the instruction-set units must
// not) and use only + - * / sqrt, the vm:: kernels and selects, every sum in one fixed order, so a
// lane computes the bits of its run flown alone.
#include "model/plant_kernel.h"
#include "util/lanes.h"
#include "util/units.h"
#include "util/vmath.h"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // lanes wider than the unit's ISA go through memory: intended
#endif

namespace ftcmc::control {

/// A kernel law's input: the measurements, the reference and the period.
template <class T>
struct LawIn {
  T Phi_m[3], omega_m[3], Va_m, alpha_m, beta_m, Phi_d[3], Phi_dot_d[3], Ts;
};
/// Its output; an estimate the law does not make is NaN.
template <class T>
struct LawOut {
  T surface_cmd[3], unsat[3], fa_est[3], fs_est[3], throttle;
};

/// Calls f(a_field, b_field) for every number of two inputs (outputs), field by field.
template <class A, class B, class F>
void for_each_in_number(A& a, B& b, F f) {
  for (int j = 0; j < 3; ++j) {
    f(a.Phi_m[j], b.Phi_m[j]);
    f(a.omega_m[j], b.omega_m[j]);
    f(a.Phi_d[j], b.Phi_d[j]);
    f(a.Phi_dot_d[j], b.Phi_dot_d[j]);
  }
  f(a.Va_m, b.Va_m), f(a.alpha_m, b.alpha_m), f(a.beta_m, b.beta_m), f(a.Ts, b.Ts);
}
template <class A, class B, class F>
void for_each_out_number(A& a, B& b, F f) {
  for (int j = 0; j < 3; ++j) {
    f(a.surface_cmd[j], b.surface_cmd[j]);
    f(a.unsat[j], b.unsat[j]);
    f(a.fa_est[j], b.fa_est[j]);
    f(a.fs_est[j], b.fs_est[j]);
  }
  f(a.throttle, b.throttle);
}

/// A law family's input and output (control/law_lanes.h): every kernel law's are LawIn and LawOut.
struct LawKernelIo {
  template <class T>
  using In = LawIn<T>;
  template <class T>
  using Out = LawOut<T>;
  template <class A, class B, class F>
  static void for_each_in(A& a, B& b, F f) {
    for_each_in_number(a, b, f);
  }
  template <class A, class B, class F>
  static void for_each_out(A& a, B& b, F f) {
    for_each_out_number(a, b, f);
  }
};

/// An angle difference wrapped to about [-pi, pi]: a - 2 pi round(a / 2 pi), exact where no turn is
/// taken off (|a| < pi), branch-free.
template <class T>
T wrap_angle(T a) {
  const T turns = vm::detail::round_small(a / T(units::kTwoPi));
  return a - turns * T(units::kTwoPi);
}

/// y = M x for a row-major 3x3 M, each row summed left to right.
template <class T>
void mat3_vec(const T M[9], const T x[3], T y[3]) {
  for (int i = 0; i < 3; ++i) y[i] = (M[3 * i] * x[0] + M[3 * i + 1] * x[1]) + M[3 * i + 2] * x[2];
}

/// x = M^-1 r by the adjugate over the determinant (row-major M): no pivoting, so no branch.
template <class T>
void solve3(const T m[9], const T r[3], T x[3]) {
  const T c00 = m[4] * m[8] - m[5] * m[7], c01 = m[5] * m[6] - m[3] * m[8], c02 = m[3] * m[7] - m[4] * m[6];
  const T c10 = m[2] * m[7] - m[1] * m[8], c11 = m[0] * m[8] - m[2] * m[6], c12 = m[1] * m[6] - m[0] * m[7];
  const T c20 = m[1] * m[5] - m[2] * m[4], c21 = m[2] * m[3] - m[0] * m[5], c22 = m[0] * m[4] - m[1] * m[3];
  const T det = (m[0] * c00 + m[1] * c01) + m[2] * c02;
  x[0] = ((c00 * r[0] + c10 * r[1]) + c20 * r[2]) / det;
  x[1] = ((c01 * r[0] + c11 * r[1]) + c21 * r[2]) / det;
  x[2] = ((c02 * r[0] + c12 * r[1]) + c22 * r[2]) / det;
}

/// y = I x for the body inertia I = [[Jx, 0, -Jxz], [0, Jy, 0], [-Jxz, 0, Jz]].
template <class T>
void inertia_times(T Jx, T Jy, T Jz, T Jxz, const T x[3], T y[3]) {
  y[0] = Jx * x[0] - Jxz * x[2];
  y[1] = Jy * x[1];
  y[2] = Jz * x[2] - Jxz * x[0];
}

/// Phi_dot = C_n omega and its inverse at phi, theta (row-major).
template <class T>
struct EulerRatesK {
  T Cn[9], Cn_inv[9];
};
template <class T>
EulerRatesK<T> euler_rates_k(T phi, T theta) {
  const T zero(0.0), one(1.0);
  T sp, cp, st, ct;
  vm::sincos(phi, sp, cp);
  vm::sincos(theta, st, ct);
  const T tt = st / ct;
  return {{one, sp * tt, cp * tt, zero, cp, -sp, zero, sp / ct, cp / ct}, {one, zero, -st, zero, cp, sp * ct, zero, -sp, cp * ct}};
}

/// NDI outer loop: omega_c = C_n^-1 (Phi_dot_d + Lambda_Phi (Phi_d - Phi_m)), the yaw error wrapped.
template <class T>
void ndi_outer_k(const T Cn_inv[9], const LawIn<T>& in, const T lambda_Phi[3], T omega_c[3]) {
  T e[3], v[3];
  for (int i = 0; i < 3; ++i) e[i] = in.Phi_d[i] - in.Phi_m[i];
  e[2] = wrap_angle(e[2]);
  for (int i = 0; i < 3; ++i) v[i] = in.Phi_dot_d[i] + lambda_Phi[i] * e[i];
  mat3_vec(Cn_inv, v, omega_c);
}

/// The NDO (paper Sec. III-A): its state starts at the first measurement, f_hat = -C_n^-1 z2.
template <class T, class M>
void ndo_start_k(M first, const T Phi_m[3], T z1[3], T z2[3]) {
  for (int i = 0; i < 3; ++i) {
    z1[i] = simd::select(first, Phi_m[i], z1[i]);
    z2[i] = simd::select(first, T(0.0), z2[i]);
  }
}
template <class T>
void ndo_estimate_k(const T Cn_inv[9], const T z2[3], T f_hat[3]) {
  mat3_vec(Cn_inv, z2, f_hat);
  for (int i = 0; i < 3; ++i) f_hat[i] = -f_hat[i];
}
/// Over the period (forward Euler): z1' = C_n omega_m + z2 - L1 e, z2' = L2 e, e = Phi_m - z1 (yaw wrapped).
template <class T>
void ndo_step_k(const T Cn[9], const LawIn<T>& in, const T l1[3], const T l2[3], T z1[3], T z2[3]) {
  T en[3], Cw[3];
  for (int i = 0; i < 3; ++i) en[i] = in.Phi_m[i] - z1[i];
  en[2] = wrap_angle(en[2]);
  mat3_vec(Cn, in.omega_m, Cw);
  for (int i = 0; i < 3; ++i) {
    const T z1dot = (Cw[i] + z2[i]) - l1[i] * en[i];
    const T z2dot = l2[i] * en[i];
    z1[i] = z1[i] + in.Ts * z1dot;
    z2[i] = z2[i] + in.Ts * z2dot;
  }
  z1[2] = wrap_angle(z1[2]);
}

/// The law's moment model's dynamic pressure terms qbar S b, qbar S c at Va, and its control
/// effectiveness M_adelta (row-major; rows roll, pitch, yaw; columns e, a, r) from the clean
/// coefficients (model::moment_model).
template <class T>
void control_effectiveness_k(const model::PlantLane<T>& m, T Va, T& qSb, T& qSc, T Md[9]) {
  namespace ac = model::ac;
  const T zero(0.0);
  const T qS = ((T(0.5) * m.rho) * Va) * Va * m.S_wing;
  qSb = qS * m.b;
  qSc = qS * m.c;
  const auto& C = m.aero;
  const T M[9] = {zero, qSb * C[ac::C_ell_delta_a], qSb * C[ac::C_ell_delta_r], qSc * C[ac::C_m_delta_e], zero, zero,
                  zero, qSb * C[ac::C_n_delta_a],   qSb * C[ac::C_n_delta_r]};
  for (int i = 0; i < 9; ++i) Md[i] = M[i];
}

/// Airspeed hold: PI about the trim throttle, the integrator held while the throttle saturates in
/// the direction the error pushes (control/airspeed_hold.h). Returns the throttle command.
template <class T>
T airspeed_hold_k(T& integral, T kp, T ki, T Va_cmd, T delta_t_trim, T Va_m, T Ts) {
  const T zero(0.0), one(1.0);
  const T ea = Va_cmd - Va_m;
  const T base = delta_t_trim + kp * ea;
  const T unsat_t = base + ki * (integral + ea * Ts);
  const auto push = ((unsat_t > one) & (ea > zero)) | ((unsat_t < zero) & (ea < zero));
  integral = simd::select(push, integral, integral + ea * Ts);
  return simd::clamp_keep_nan(base + ki * integral, zero, one);
}

}  // namespace ftcmc::control

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
