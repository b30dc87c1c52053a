#pragma once
// INDI (control/indi.h) as one kernel on T = double or simd::Lanes<W, Isa>: IndiLaw::step runs it on
// one lane, a lockstep batch on W lanes (control/law_lanes_<isa>.cpp), under the rules of
// control/law_kernel.h.
#include <limits>

#include "control/law_kernel.h"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // lanes wider than the unit's ISA go through memory: intended
#endif

namespace ftcmc::control {

/// The options of an INDI law that shape its arithmetic.
struct IndiShape {
  bool ndo = false;  ///< the NDO's gyro-fault estimate corrects the rates (indi_ndo)
  friend bool operator==(const IndiShape&, const IndiShape&) = default;
};

/// A run's numbers.
template <class T>
struct IndiLane {
  T lambda_Phi[3], lambda_omega[3];  ///< NDI outer-loop gain, angular-acceleration gain [1/s]
  T wn2, two_zeta_wn;                ///< the low-pass: wn^2 [1/s^2], 2 zeta wn [1/s]
  T Jx, Jy, Jz, Jxz;                 ///< the law's inertia [kg m^2]
  T limit[3], rate_limit[3], lag[3]; ///< the law's servo model of e, a, r: limit [rad], rate limit [rad/s] (0: none), 1 - exp(-dt/tau)
  T Va_cmd, delta_t_trim, kp, ki;    ///< airspeed hold
  T l1[3], l2[3];                    ///< NDO gains (diagonals of L1, L2)
  model::PlantLane<T> model;         ///< the law's clean aircraft (control effectiveness)
};

/// A run's state between steps.
template <class T>
struct IndiState {
  T first;                          ///< 1 before the first step, else 0
  T z1[3], z2[3];                   ///< NDO
  T rate_y[3], rate_ydot[3];        ///< the low-pass of the (corrected) rates
  T surf_y[3], surf_ydot[3];        ///< the same low-pass of the modelled surface positions
  T surf_model[3];                  ///< the law's servo-model estimate of the surface positions [rad]
  T integral;                       ///< airspeed hold's integrator
};

/// y'' = wn^2 (u - y) - 2 zeta wn y', one semi-implicit Euler step over dt. With x = wn dt its update
/// matrix has determinant 1 - 2 zeta x and trace 2 - x^2 - 2 zeta x; the Jury conditions reduce to
/// x^2 + 4 zeta x < 4 (lowpass2_stable).
template <class T>
void lowpass2_step_k(T& y, T& ydot, T u, T wn2, T two_zeta_wn, T dt) {
  ydot = ydot + dt * (wn2 * (u - y) - two_zeta_wn * ydot);
  y = y + dt * ydot;
}

/// The INDI surface command: delta_f + M_delta^-1 I (nu - omega_dot_f) (row-major M_delta).
template <class T>
void indi_command_k(T Jx, T Jy, T Jz, T Jxz, const T Md[9], const T nu[3], const T omega_dot_f[3], const T delta_f[3],
                    T delta[3]) {
  T a[3], Ia[3], d[3];
  for (int i = 0; i < 3; ++i) a[i] = nu[i] - omega_dot_f[i];
  inertia_times(Jx, Jy, Jz, Jxz, a, Ia);
  solve3(Md, Ia, d);
  for (int i = 0; i < 3; ++i) delta[i] = delta_f[i] + d[i];
}

/// One control period of INDI.
template <class T>
void indi_step_k(const IndiShape& sh, const IndiLane<T>& p, IndiState<T>& s, const LawIn<T>& in, LawOut<T>& out) {
  using simd::select;
  const T zero(0.0), nan(std::numeric_limits<double>::quiet_NaN());
  const auto first = s.first > T(0.5);
  const T Ts = in.Ts;

  ndo_start_k(first, in.Phi_m, s.z1, s.z2);
  const EulerRatesK<T> E = euler_rates_k(in.Phi_m[0], in.Phi_m[1]);
  T f_hat[3] = {zero, zero, zero};
  if (sh.ndo) ndo_estimate_k(E.Cn_inv, s.z2, f_hat);

  // The rates and the modelled surface positions through the same filter (synchronised), which
  // starts at its first input.
  for (int i = 0; i < 3; ++i) {
    const T omega = in.omega_m[i] - f_hat[i];
    T y = s.rate_y[i], ydot = s.rate_ydot[i];
    lowpass2_step_k(y, ydot, omega, p.wn2, p.two_zeta_wn, Ts);
    s.rate_y[i] = select(first, omega, y);
    s.rate_ydot[i] = select(first, zero, ydot);
    y = s.surf_y[i], ydot = s.surf_ydot[i];
    lowpass2_step_k(y, ydot, s.surf_model[i], p.wn2, p.two_zeta_wn, Ts);
    s.surf_y[i] = select(first, s.surf_model[i], y);
    s.surf_ydot[i] = select(first, zero, ydot);
  }

  T omega_c[3], nu[3];
  ndi_outer_k(E.Cn_inv, in, p.lambda_Phi, omega_c);
  for (int i = 0; i < 3; ++i) nu[i] = p.lambda_omega[i] * (omega_c[i] - s.rate_y[i]);
  T qSb, qSc, Md[9];
  control_effectiveness_k(p.model, in.Va_m, qSb, qSc, Md);
  indi_command_k(p.Jx, p.Jy, p.Jz, p.Jxz, Md, nu, s.rate_ydot, s.surf_y, out.unsat);
  for (int j = 0; j < 3; ++j) {
    out.surface_cmd[j] = simd::clamp_keep_nan(out.unsat[j], -p.limit[j], p.limit[j]);
    out.fa_est[j] = nan;
  }

  out.throttle = airspeed_hold_k(s.integral, p.kp, p.ki, p.Va_cmd, p.delta_t_trim, in.Va_m, Ts);
  if (sh.ndo) ndo_step_k(E.Cn, in, p.l1, p.l2, s.z1, s.z2);
  for (int i = 0; i < 3; ++i) out.fs_est[i] = sh.ndo ? f_hat[i] : nan;

  // The law's model of where its commands take the surfaces over the next period
  // (model::servo_step: a first-order lag, rate-limited, within the limits).
  for (int j = 0; j < 3; ++j) {
    const T lo = -p.limit[j], hi = p.limit[j], rl = p.rate_limit[j] * Ts;
    const T prev = s.surf_model[j];
    T step = (simd::clamp_keep_nan(out.surface_cmd[j], lo, hi) - prev) * p.lag[j];
    step = select(p.rate_limit[j] > zero, simd::clamp_keep_nan(step, -rl, rl), step);
    s.surf_model[j] = simd::clamp_keep_nan(select(first, prev, prev + step), lo, hi);
  }
  s.first = zero;
}

/// INDI as a family of lanes (control/law_lanes.h).
struct IndiKernel : LawKernelIo {
  using Shape = IndiShape;
  template <class T>
  using Lane = IndiLane<T>;
  template <class T>
  using State = IndiState<T>;
  template <class A, class B, class F>
  static void for_each_lane_number(A& a, B& b, F f) {
    for (int i = 0; i < 3; ++i) {
      f(a.lambda_Phi[i], b.lambda_Phi[i]), f(a.lambda_omega[i], b.lambda_omega[i]);
      f(a.limit[i], b.limit[i]), f(a.rate_limit[i], b.rate_limit[i]), f(a.lag[i], b.lag[i]);
      f(a.l1[i], b.l1[i]), f(a.l2[i], b.l2[i]);
    }
    f(a.wn2, b.wn2), f(a.two_zeta_wn, b.two_zeta_wn);
    f(a.Jx, b.Jx), f(a.Jy, b.Jy), f(a.Jz, b.Jz), f(a.Jxz, b.Jxz);
    f(a.Va_cmd, b.Va_cmd), f(a.delta_t_trim, b.delta_t_trim), f(a.kp, b.kp), f(a.ki, b.ki);
  }
  template <class L>
  static void set_lane(Lane<L>& lanes, int i, const Lane<double>& p) {
    for_each_lane_number(lanes, p, [i](L& a, const double& b) { a.set(i, b); });
    model::put_lane(lanes.model, i, p.model);
  }
  template <class A, class B, class F>
  static void for_each_state(A& a, B& b, const Shape&, F f) {
    f(a.first, b.first);
    for (int i = 0; i < 3; ++i) {
      f(a.z1[i], b.z1[i]), f(a.z2[i], b.z2[i]);
      f(a.rate_y[i], b.rate_y[i]), f(a.rate_ydot[i], b.rate_ydot[i]);
      f(a.surf_y[i], b.surf_y[i]), f(a.surf_ydot[i], b.surf_ydot[i]);
      f(a.surf_model[i], b.surf_model[i]);
    }
    f(a.integral, b.integral);
  }
  template <class T>
  static void step(const Shape& sh, const Lane<T>& p, State<T>& s, const LawIn<T>& in, LawOut<T>& out) {
    indi_step_k(sh, p, s, in, out);
  }
};

}  // namespace ftcmc::control

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
