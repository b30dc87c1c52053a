#pragma once
// The seed paper's law as one Controller: NDO -> NDI outer/inner -> RBF compensation, and the
// airspeed hold on throttle. The RBF and the NDO are options; the four names ndi, ndi_rbf, ndi_ndo
// and ndi_rbf_ndo are its four combinations.
#include <optional>

#include "control/controller.h"
#include "observer/ndo.h"

namespace ftcmc::control {

struct PaperLawOptions {
  bool rbf = true;
  bool ndo = true;
  /// Replaces rbf.gamma when set: ndi_rbf_ndo_ext's lateral adaptation gains (docs/controller.md).
  std::optional<Eigen::Vector3d> rbf_gamma;
};

class PaperLaw final : public Controller {
 public:
  PaperLaw(const ControllerContext& ctx, PaperLawOptions opt);
  ControllerOutput step(const ControllerInput& in) override;

 private:
  PaperLawOptions opt_;
  const model::AircraftParams& ac_;
  const ControllerConfig& cfg_;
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
