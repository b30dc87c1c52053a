#pragma once
// The loop's side of a kernel law (control/law_kernel.h): its input from the loop's and its output as
// the loop's, and its lanes as the loop's LawLanes. A kernel law's class Law exposes shape(), lane()
// and state() (PaperLaw, IndiLaw).
#include <memory>
#include <utility>

#include "control/controller.h"
#include "control/law_lanes.h"

namespace ftcmc::control {

LawIn<double> law_kernel_input(const ControllerInput& in);
ControllerOutput law_kernel_output(const LawOut<double>& out);

template <class Law, class K>
class KernelLawLanes final : public LawLanes {
 public:
  KernelLawLanes(std::unique_ptr<LaneKernel<K>> k, const typename K::Shape& shape) : k_(std::move(k)), shape_(shape) {}
  int width() const override { return k_->width(); }
  bool accepts(const Controller& law) const override {
    const auto* p = dynamic_cast<const Law*>(&law);
    return p && p->shape() == shape_;
  }
  void set_lane(int i, const Controller& law) override { k_->set_lane(i, static_cast<const Law&>(law).lane()); }
  void step(Controller* const* laws, const ControllerInput* in, ControllerOutput* out) override {
    const int W = k_->width();
    for (int i = 0; i < W; ++i) {
      state_[i] = laws[i] ? &static_cast<Law*>(laws[i])->state() : nullptr;
      if (laws[i]) in_[i] = law_kernel_input(in[i]);
    }
    k_->step(shape_, state_, in_, out_);
    for (int i = 0; i < W; ++i)
      if (laws[i]) out[i] = law_kernel_output(out_[i]);
  }

 private:
  static constexpr int kMax = model::kMaxSimdWidth;
  std::unique_ptr<LaneKernel<K>> k_;
  typename K::Shape shape_;
  typename LaneKernel<K>::State* state_[kMax] = {};
  LawIn<double> in_[kMax];
  LawOut<double> out_[kMax];
};

/// Law's lanes on the instruction set, or null: one lane, where step() is the kernel already.
template <class Law, class K>
std::unique_ptr<LawLanes> make_kernel_law_lanes(model::SimdIsa isa, const typename K::Shape& shape) {
  std::unique_ptr<LaneKernel<K>> k = make_lane_kernel(isa, K{});
  if (!k) return nullptr;
  return std::make_unique<KernelLawLanes<Law, K>>(std::move(k), shape);
}

}  // namespace ftcmc::control
