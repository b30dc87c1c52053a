#pragma once
// LaneKernel on Lanes<W, Isa>: included by one unit per instruction set, each with its own target
// flags and its own Isa tag (no symbol shared between them).
#include "control/law_lanes.h"
#include "model/plant_batch_impl.h"  // CleanUpperOnExit
#include "util/lanes.h"

namespace ftcmc::control::detail {

template <class K, int W, class Isa>
class LaneKernelOn final : public LaneKernel<K> {
  using L = simd::Lanes<W, Isa>;
  using Base = LaneKernel<K>;

 public:
  int width() const override { return W; }
  void set_lane(int i, const typename Base::Lane& p) override {
    const model::detail::CleanUpperOnExit clean;
    K::set_lane(lanes_, i, p);
  }
  void step(const typename Base::Shape& shape, typename Base::State* const* state, const typename Base::In* in,
            typename Base::Out* out) override {
    const model::detail::CleanUpperOnExit clean;
    int any = -1;
    for (int i = 0; i < W; ++i)
      if (state[i]) any = i;
    if (any < 0) return;
    // An idle lane computes a busy lane's step: numbers never read, never written back.
    typename K::template State<L> s;
    typename K::template In<L> x;
    for (int i = 0; i < W; ++i) {
      const int from = state[i] ? i : any;
      K::for_each_state(s, *state[from], shape, [i](L& a, const double& b) { a.set(i, b); });
      K::for_each_in(x, in[from], [i](L& a, const double& b) { a.set(i, b); });
    }
    typename K::template Out<L> y;
    K::step(shape, lanes_, s, x, y);
    for (int i = 0; i < W; ++i) {
      if (!state[i]) continue;
      K::for_each_state(*state[i], s, shape, [i](double& a, const L& b) { a = b[i]; });
      K::for_each_out(out[i], y, [i](double& a, const L& b) { a = b[i]; });
    }
  }

 private:
  typename K::template Lane<L> lanes_{};
};

}  // namespace ftcmc::control::detail
