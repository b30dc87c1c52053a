#include "model/state.h"

#include <algorithm>
#include <cmath>

#include "model/plant_kernel.h"
#include "util/vmath.h"

namespace ftcmc::model {

Eigen::Vector4d quat_from_euler(double phi, double theta, double psi) {
  double cph, sph, cth, sth, cps, sps;
  vm::sincos(phi / 2, sph, cph);
  vm::sincos(theta / 2, sth, cth);
  vm::sincos(psi / 2, sps, cps);
  return {cps * cth * cph + sps * sth * sph, cps * cth * sph - sps * sth * cph,
          cps * sth * cph + sps * cth * sph, sps * cth * cph - cps * sth * sph};
}

Eigen::Vector3d euler_from_quat(const Eigen::Vector4d& q) {
  // The kernel a lockstep batch runs on its lanes, so that both give the same bits.
  const double qa[4] = {q[0], q[1], q[2], q[3]};
  double Phi[3];
  euler_of_quaternion(qa, Phi);
  return {Phi[0], Phi[1], Phi[2]};
}

Eigen::Matrix3d rotation_body_to_ned(const Eigen::Vector4d& q) {
  const Eigen::Vector4d e = q.normalized();
  const double e0 = e[0], e1 = e[1], e2 = e[2], e3 = e[3];
  Eigen::Matrix3d R;
  R << e1 * e1 + e0 * e0 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e3 * e0), 2 * (e1 * e3 + e2 * e0),
      2 * (e1 * e2 + e3 * e0), e2 * e2 + e0 * e0 - e1 * e1 - e3 * e3, 2 * (e2 * e3 - e1 * e0),
      2 * (e1 * e3 - e2 * e0), 2 * (e2 * e3 + e1 * e0), e3 * e3 + e0 * e0 - e1 * e1 - e2 * e2;
  return R;
}

Eigen::Matrix3d rotation_body_to_ned(double phi, double theta, double psi) {
  double cph, sph, cth, sth, cps, sps;
  vm::sincos(phi, sph, cph);
  vm::sincos(theta, sth, cth);
  vm::sincos(psi, sps, cps);
  Eigen::Matrix3d R;
  R << cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps,
      cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps,
      -sth, sph * cth, cph * cth;
  return R;
}

Eigen::Vector3d euler_rates(double phi, double theta, const Eigen::Vector3d& w) {
  double cph, sph, sth, cth;
  vm::sincos(phi, sph, cph);
  vm::sincos(theta, sth, cth);
  const double tth = sth / cth;
  return {w[0] + sph * tth * w[1] + cph * tth * w[2], cph * w[1] - sph * w[2],
          (sph * w[1] + cph * w[2]) / cth};
}

StateVec state_from_euler(const EulerStateVec& xe) {
  StateVec x;
  x.segment<6>(0) = xe.segment<6>(0);
  x.segment<4>(idx::e0) = quat_from_euler(xe[6], xe[7], xe[8]);
  x.segment<3>(idx::p) = xe.segment<3>(9);
  return x;
}

EulerStateVec euler_from_state(const StateVec& x) {
  EulerStateVec xe;
  xe.segment<6>(0) = x.segment<6>(0);
  xe.segment<3>(6) = euler_from_quat(x.segment<4>(idx::e0));
  xe.segment<3>(9) = x.segment<3>(idx::p);
  return xe;
}

}  // namespace ftcmc::model
