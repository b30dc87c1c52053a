#pragma once
// The paper's law (Sec. III: the NDO, the NDI outer and inner loops, the RBF compensation, and the
// airspeed hold on throttle) as one kernel on T = double or simd::Lanes<W, Isa>: PaperLaw::step runs
// it on one lane, a lockstep batch on W lanes (control/law_lanes_<isa>.cpp), under the rules of
// control/law_kernel.h. The 3x3 inner-loop solve is closed-form (solve3).
#include <cstdint>
#include <limits>

#include "control/law_kernel.h"

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"  // lanes wider than the unit's ISA go through memory: intended
#endif

namespace ftcmc::control {

inline constexpr int kMaxPaperLawFeatures = 32;  ///< per surface (control/rbf.h's kMaxRbfFeatures)

/// The options of a paper law that shape its arithmetic: runs fly in one batch only where they agree.
struct PaperLawShape {
  bool ndo = false;            ///< the NDO's gyro-fault estimate corrects the rates
  bool rbf = false;            ///< the RBF compensates the actuator faults
  bool feedforward = false;    ///< I omega_c_dot in the inner loop
  bool rate_input = false;     ///< the RBF's kernels on (command, axis rate), else on the command
  int centres = 7;             ///< per input dimension
  bool constant_unit = true;
  int modification = 0;        ///< 0 none, 1 sigma, 2 e (control::RbfModification)
  bool paper_printed = false;  ///< the adaptation's printed sign (control::RbfLaw::PaperPrinted)
  bool projection = false;     ///< a projection bound is set
  model::PlantStructure plant; ///< the law's propulsion model
  /// Always inlined: the instruction-set units call it too, and an out-of-line copy compiled with
  /// their flags could be the one the linker keeps for every caller.
  [[gnu::always_inline]] inline int features() const { return (rate_input ? centres * centres : centres) + (constant_unit ? 1 : 0); }
  friend bool operator==(const PaperLawShape&, const PaperLawShape&) = default;
};

/// A run's numbers: gains, the law's model of the aircraft, and the RBF's grid.
template <class T>
struct PaperLawLane {
  T lambda_Phi[3], lambda_omega[3];  ///< NDI outer and inner gains [1/s]
  T ff_tau;                          ///< low-pass of the differenced omega_c [s]
  T Jx, Jy, Jz, Jxz;                 ///< the law's inertia [kg m^2]
  T limit[3];                        ///< surface limits e, a, r [rad]
  T Va_cmd, delta_t_trim, kp, ki;    ///< airspeed hold
  T l1[3], l2[3];                    ///< NDO gains (diagonals of L1, L2)
  T gamma[3], sigma, e_mod, projection_bound;
  T centre_min, centre_step, inv2w2, rate_scale;
  model::PlantLane<T> model;  ///< the law's clean aircraft (moment model and propulsion)
};

/// A run's state between steps.
template <class T>
struct PaperLawState {
  T first;  ///< 1 before the first step, else 0
  T z1[3], z2[3];  ///< NDO: attitude estimate and disturbance estimate
  T omega_c_prev[3], omega_c_dot[3];
  T integral;     ///< airspeed hold's integrator
  T delta_t_cmd;  ///< the last throttle command (the moment model's)
  T W[3][kMaxPaperLawFeatures];  ///< RBF weights, per surface
};

/// Calls f(a_field, b_field) for every number of two lanes (gather and scatter, field by field).
template <class A, class B, class F>
void for_each_number(A& a, B& b, F f) {
  for (int i = 0; i < 3; ++i) {
    f(a.lambda_Phi[i], b.lambda_Phi[i]);
    f(a.lambda_omega[i], b.lambda_omega[i]);
    f(a.limit[i], b.limit[i]);
    f(a.l1[i], b.l1[i]);
    f(a.l2[i], b.l2[i]);
    f(a.gamma[i], b.gamma[i]);
  }
  f(a.ff_tau, b.ff_tau);
  f(a.Jx, b.Jx), f(a.Jy, b.Jy), f(a.Jz, b.Jz), f(a.Jxz, b.Jxz);
  f(a.Va_cmd, b.Va_cmd), f(a.delta_t_trim, b.delta_t_trim), f(a.kp, b.kp), f(a.ki, b.ki);
  f(a.sigma, b.sigma), f(a.e_mod, b.e_mod), f(a.projection_bound, b.projection_bound);
  f(a.centre_min, b.centre_min), f(a.centre_step, b.centre_step), f(a.inv2w2, b.inv2w2), f(a.rate_scale, b.rate_scale);
}
/// The same for every number of two states whose RBF has n features per surface.
template <class A, class B, class F>
void for_each_state_number(A& a, B& b, int n, F f) {
  f(a.first, b.first);
  for (int i = 0; i < 3; ++i) {
    f(a.z1[i], b.z1[i]);
    f(a.z2[i], b.z2[i]);
    f(a.omega_c_prev[i], b.omega_c_prev[i]);
    f(a.omega_c_dot[i], b.omega_c_dot[i]);
    for (int k = 0; k < n; ++k) f(a.W[i][k], b.W[i][k]);
  }
  f(a.integral, b.integral);
  f(a.delta_t_cmd, b.delta_t_cmd);
}

/// One control period of the paper's law.
template <class T>
void paper_law_step_k(const PaperLawShape& sh, const PaperLawLane<T>& p, PaperLawState<T>& s, const LawIn<T>& in,
                      LawOut<T>& out) {
  using simd::select;
  namespace ac = model::ac;
  const T zero(0.0), one(1.0), nan(std::numeric_limits<double>::quiet_NaN());
  const auto first = s.first > T(0.5);
  const T Ts = in.Ts;

  // The NDO starts at the first measurement; its gyro-fault estimate corrects the rates.
  ndo_start_k(first, in.Phi_m, s.z1, s.z2);
  const EulerRatesK<T> E = euler_rates_k(in.Phi_m[0], in.Phi_m[1]);
  T f_hat[3] = {zero, zero, zero}, omega[3];
  if (sh.ndo) ndo_estimate_k(E.Cn_inv, s.z2, f_hat);
  for (int i = 0; i < 3; ++i) omega[i] = in.omega_m[i] - f_hat[i];

  // NDI outer loop.
  T omega_c[3];
  ndi_outer_k(E.Cn_inv, in, p.lambda_Phi, omega_c);
  if (sh.feedforward) {
    const T a = Ts / (p.ff_tau + Ts);
    for (int i = 0; i < 3; ++i) {
      const T next = s.omega_c_dot[i] + a * ((omega_c[i] - s.omega_c_prev[i]) / Ts - s.omega_c_dot[i]);
      s.omega_c_dot[i] = select(first, s.omega_c_dot[i], next);
    }
  }
  for (int i = 0; i < 3; ++i) s.omega_c_prev[i] = omega_c[i];

  // The law's moment model at the measured air data (model::moment_model, the clean coefficients).
  const model::PlantLane<T>& m = p.model;
  const T Va = in.Va_m;
  const auto moving = Va > T(model::kMinVa);
  const T two_Va = select(moving, T(2) * Va, one);
  const T cq = select(moving, (m.c * omega[1]) / two_Va, zero);
  const T bp = select(moving, (m.b * omega[0]) / two_Va, zero);
  const T br = select(moving, (m.b * omega[2]) / two_Va, zero);
  T qSb, qSc, Md[9];
  control_effectiveness_k(m, Va, qSb, qSc, Md);
  T thrust, torque;
  model::propulsion_k(sh.plant, m, Va, s.delta_t_cmd, thrust, torque);
  const auto& C = m.aero;
  const T M_a0[3] = {qSb * (((C[ac::C_ell_0] + C[ac::C_ell_beta] * in.beta_m) + C[ac::C_ell_p] * bp) + C[ac::C_ell_r] * br) - torque,
                     qSc * ((C[ac::C_m_0] + C[ac::C_m_alpha] * in.alpha_m) + C[ac::C_m_q] * cq),
                     qSb * (((C[ac::C_n_0] + C[ac::C_n_beta] * in.beta_m) + C[ac::C_n_p] * bp) + C[ac::C_n_r] * br)};

  // NDI inner loop: delta = M_adelta^-1 (I (Lambda_omega (omega_c - omega) + omega_c_dot) + omega x I omega - M_a0).
  T w[3], Iw[3], Iv[3], rhs[3], delta_nom[3];
  for (int i = 0; i < 3; ++i) w[i] = p.lambda_omega[i] * (omega_c[i] - omega[i]) + s.omega_c_dot[i];
  inertia_times(p.Jx, p.Jy, p.Jz, p.Jxz, omega, Iw);
  inertia_times(p.Jx, p.Jy, p.Jz, p.Jxz, w, Iv);
  rhs[0] = (Iv[0] + (omega[1] * Iw[2] - omega[2] * Iw[1])) - M_a0[0];
  rhs[1] = (Iv[1] + (omega[2] * Iw[0] - omega[0] * Iw[2])) - M_a0[1];
  rhs[2] = (Iv[2] + (omega[0] * Iw[1] - omega[1] * Iw[0])) - M_a0[2];
  solve3(Md, rhs, delta_nom);

  // RBF compensation: delta_hat_j = W_j . phi_j(z_j), z_j the command over its limit.
  const int n = sh.features();
  T phi[3][kMaxPaperLawFeatures];
  T delta_hat[3] = {zero, zero, zero};
  if (sh.rbf) {
    const int axis[3] = {1, 0, 2};  // elevator -> q, aileron -> p, rudder -> r
    for (int j = 0; j < 3; ++j) {
      const T z = delta_nom[j] / p.limit[j];
      int k = 0;
      if (!sh.rate_input) {
        // Evenly spaced centres: g_{i+1} = g_i r_i, r_{i+1} = r_i q (two exponentials serve them all).
        const T d0 = z - p.centre_min;
        T g = vm::exp(-d0 * d0 * p.inv2w2);
        T r = vm::exp(p.inv2w2 * (T(2) * d0 * p.centre_step - p.centre_step * p.centre_step));
        const T q = vm::exp(T(-2) * p.inv2w2 * p.centre_step * p.centre_step);
        for (int i = 0; i < sh.centres; ++i, ++k) {
          phi[j][k] = g;
          g = g * r;
          r = r * q;
        }
      } else {
        const T zr = omega[axis[j]] / p.rate_scale;
        for (int i = 0; i < sh.centres; ++i)
          for (int l = 0; l < sh.centres; ++l, ++k) {
            const T d1 = z - (p.centre_min + T(static_cast<double>(i)) * p.centre_step);
            const T d2 = zr - (p.centre_min + T(static_cast<double>(l)) * p.centre_step);
            phi[j][k] = vm::exp(-(d1 * d1 + d2 * d2) * p.inv2w2);
          }
      }
      if (sh.constant_unit) phi[j][k] = one;
      T sum = s.W[j][0] * phi[j][0];
      for (int i = 1; i < n; ++i) sum = sum + s.W[j][i] * phi[j][i];
      delta_hat[j] = sum;
    }
  }
  for (int j = 0; j < 3; ++j) {
    out.unsat[j] = sh.rbf ? delta_nom[j] - delta_hat[j] : delta_nom[j];
    out.surface_cmd[j] = simd::clamp_keep_nan(out.unsat[j], -p.limit[j], p.limit[j]);
    out.fa_est[j] = sh.rbf ? delta_hat[j] : nan;
  }
  if (sh.rbf) {
    // W_dot = -Gamma phi e^T M_adelta (the printed law: +), a surface's weights held while its
    // command saturates (anti-windup), with leakage and a projection onto ||W_j|| <= bound.
    T eo[3], g[3];
    for (int i = 0; i < 3; ++i) eo[i] = omega_c[i] - omega[i];
    for (int j = 0; j < 3; ++j) g[j] = (Md[j] * eo[0] + Md[3 + j] * eo[1]) + Md[6 + j] * eo[2];
    const T sign(sh.paper_printed ? 1.0 : -1.0);
    T leak = zero;
    if (sh.modification == 1) leak = p.sigma;
    if (sh.modification == 2) leak = p.e_mod * simd::sqrt((eo[0] * eo[0] + eo[1] * eo[1]) + eo[2] * eo[2]);
    for (int j = 0; j < 3; ++j) {
      const auto frozen = simd::abs(out.unsat[j]) > p.limit[j];
      const T gj = Ts * p.gamma[j];
      const T keep = one - gj * leak, drive = (gj * sign) * g[j];
      T next[kMaxPaperLawFeatures] = {};
      for (int i = 0; i < n; ++i) next[i] = keep * s.W[j][i] + drive * phi[j][i];
      if (sh.projection) {
        T sq = next[0] * next[0];
        for (int i = 1; i < n; ++i) sq = sq + next[i] * next[i];
        const T nrm = simd::sqrt(sq);
        const auto over = nrm > p.projection_bound;
        const T scale = p.projection_bound / select(over, nrm, one);
        for (int i = 0; i < n; ++i) next[i] = select(over, next[i] * scale, next[i]);
      }
      for (int i = 0; i < n; ++i) s.W[j][i] = select(frozen, s.W[j][i], next[i]);
    }
  }

  // Airspeed hold on throttle.
  s.delta_t_cmd = airspeed_hold_k(s.integral, p.kp, p.ki, p.Va_cmd, p.delta_t_trim, in.Va_m, Ts);
  out.throttle = s.delta_t_cmd;

  // The NDO over the period.
  if (sh.ndo) ndo_step_k(E.Cn, in, p.l1, p.l2, s.z1, s.z2);
  for (int i = 0; i < 3; ++i) out.fs_est[i] = sh.ndo ? f_hat[i] : nan;
  s.first = zero;
}

/// The paper's law as a family of lanes (control/law_lanes.h).
struct PaperLawKernel : LawKernelIo {
  using Shape = PaperLawShape;
  template <class T>
  using Lane = PaperLawLane<T>;
  template <class T>
  using State = PaperLawState<T>;
  template <class L>
  static void set_lane(Lane<L>& lanes, int i, const Lane<double>& p) {
    for_each_number(lanes, p, [i](L& a, const double& b) { a.set(i, b); });
    model::put_lane(lanes.model, i, p.model);
  }
  template <class A, class B, class F>
  static void for_each_state(A& a, B& b, const Shape& sh, F f) {
    for_each_state_number(a, b, sh.features(), f);
  }
  template <class T>
  static void step(const Shape& sh, const Lane<T>& p, State<T>& s, const LawIn<T>& in, LawOut<T>& out) {
    paper_law_step_k(sh, p, s, in, out);
  }
};

}  // namespace ftcmc::control

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
