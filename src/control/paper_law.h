#pragma once
// The seed paper's law as one Controller: NDO -> NDI outer/inner -> RBF compensation, and the
// airspeed hold on throttle. The RBF and the NDO are options; the four names ndi, ndi_rbf, ndi_ndo
// and ndi_rbf_ndo are its four combinations. Its arithmetic is control/paper_law_kernel.h, on one
// lane here and on W lanes in a lockstep batch (make_lanes).
#include <memory>

#include "control/controller.h"
#include "control/paper_law_kernel.h"
#include "control/settings.h"
#include "observer/ndo.h"

namespace ftcmc::control {

/// Everything the paper's law flies with: the NDI loops of [controller], the network of [rbf] (its
/// gains replaced by [rbf_ext] for ndi_rbf_ndo_ext), [airspeed], and whether the RBF flies.
struct PaperLawSettings {
  NdiSettings ndi;
  RbfParams rbf;
  AirspeedHoldGains airspeed;
  bool use_rbf = true;
};

class PaperLaw final : public Controller {
 public:
  /// `ndo`: the NDO whose gyro-fault estimate corrects the rates, or null (no NDO).
  PaperLaw(const ControllerContext& ctx, const PaperLawSettings& settings, std::shared_ptr<const observer::NdoDesign> ndo);
  ControllerOutput step(const ControllerInput& in) override;
  const observer::NdoDesign* ndo_design() const override { return ndo_design_.get(); }
  std::unique_ptr<LawLanes> make_lanes(model::SimdIsa isa) const override;

  // The kernel's view of the law, for its lanes.
  const PaperLawShape& shape() const { return shape_; }
  const PaperLawLane<double>& lane() const { return lane_; }
  PaperLawState<double>& state() { return state_; }

 private:
  std::shared_ptr<const observer::NdoDesign> ndo_design_;
  PaperLawShape shape_;
  PaperLawLane<double> lane_;
  PaperLawState<double> state_;
};

}  // namespace ftcmc::control
