#pragma once
// The seed paper's law as one Controller: NDO -> NDI outer/inner -> RBF compensation, and the
// airspeed hold on throttle. The RBF and the NDO are options; the four names ndi, ndi_rbf, ndi_ndo
// and ndi_rbf_ndo are its four combinations.
#include <memory>

#include "control/controller.h"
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

 private:
  PaperLawSettings cfg_;
  std::shared_ptr<const observer::NdoDesign> ndo_design_;
  const model::AircraftParams& ac_;
  Eigen::Matrix3d I_;
  Eigen::Vector3d limits_;
  RbfCompensator rbf_;
  observer::Ndo ndo_;
  AirspeedHold hold_;
  double delta_t_cmd_;
  Eigen::Vector3d omega_c_prev_ = Eigen::Vector3d::Zero(), omega_c_dot_ = Eigen::Vector3d::Zero();
  bool first_ = true;
};

}  // namespace ftcmc::control
