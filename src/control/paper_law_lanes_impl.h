#pragma once
// PaperLawLaneKernel on Lanes<W, Isa>: included by one unit per instruction set, each with its own
// target flags and its own Isa tag (no symbol shared between them).
#include "control/paper_law_lanes.h"
#include "model/plant_batch_impl.h"  // CleanUpperOnExit
#include "util/lanes.h"

namespace ftcmc::control::detail {

template <int W, class Isa>
class PaperLawLanes final : public PaperLawLaneKernel {
  using L = simd::Lanes<W, Isa>;

 public:
  int width() const override { return W; }
  void set_lane(int i, const PaperLawLane<double>& p) override {
    const model::detail::CleanUpperOnExit clean;
    for_each_number(lanes_, p, [i](L& a, const double& b) { a.set(i, b); });
    model::put_lane(lanes_.model, i, p.model);
  }
  void step(const PaperLawShape& shape, PaperLawState<double>* const* state, const PaperLawIn<double>* in,
            PaperLawOut<double>* out) override {
    const model::detail::CleanUpperOnExit clean;
    int any = -1;
    for (int i = 0; i < W; ++i)
      if (state[i]) any = i;
    if (any < 0) return;
    // An idle lane computes a busy lane's step: numbers never read, never written back.
    const int n = shape.features();
    PaperLawState<L> s;
    PaperLawIn<L> x;
    for (int i = 0; i < W; ++i) {
      const int from = state[i] ? i : any;
      for_each_state_number(s, *state[from], n, [i](L& a, const double& b) { a.set(i, b); });
      const PaperLawIn<double>& u = in[from];
      for (int j = 0; j < 3; ++j) {
        x.Phi_m[j].set(i, u.Phi_m[j]);
        x.omega_m[j].set(i, u.omega_m[j]);
        x.Phi_d[j].set(i, u.Phi_d[j]);
        x.Phi_dot_d[j].set(i, u.Phi_dot_d[j]);
      }
      x.Va_m.set(i, u.Va_m);
      x.alpha_m.set(i, u.alpha_m);
      x.beta_m.set(i, u.beta_m);
      x.Ts.set(i, u.Ts);
    }
    PaperLawOut<L> y;
    paper_law_step_k(shape, lanes_, s, x, y);
    for (int i = 0; i < W; ++i) {
      if (!state[i]) continue;
      for_each_state_number(*state[i], s, n, [i](double& a, const L& b) { a = b[i]; });
      PaperLawOut<double>& o = out[i];
      for (int j = 0; j < 3; ++j) {
        o.surface_cmd[j] = y.surface_cmd[j][i];
        o.unsat[j] = y.unsat[j][i];
        o.fa_est[j] = y.fa_est[j][i];
        o.fs_est[j] = y.fs_est[j][i];
      }
      o.throttle = y.throttle[i];
    }
  }

 private:
  PaperLawLane<L> lanes_{};
};

}  // namespace ftcmc::control::detail
