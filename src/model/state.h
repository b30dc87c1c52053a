#pragma once
// Plant state layout and attitude conversions. SI units, radians.
#include <Eigen/Core>

namespace ftcmc::model {

/// [pn pe pd (NED, m) | u v w (body, m/s) | e0 e1 e2 e3 (body->NED quaternion) | p q r (body, rad/s)]
using StateVec = Eigen::Matrix<double, 13, 1>;
/// The 12-element Euler form used at the interfaces: pn,pe,pd,u,v,w,phi,theta,psi,p,q,r.
using EulerStateVec = Eigen::Matrix<double, 12, 1>;

namespace idx {
enum : int { pn = 0, pe, pd, u, v, w, e0, e1, e2, e3, p, q, r };
}

/// Quaternion (e0 scalar first) from 3-2-1 Euler angles.
Eigen::Vector4d quat_from_euler(double phi, double theta, double psi);
/// 3-2-1 Euler angles (phi, theta, psi) from a unit quaternion.
Eigen::Vector3d euler_from_quat(const Eigen::Vector4d& e);
/// Rotation body -> NED from a quaternion (normalised inside).
Eigen::Matrix3d rotation_body_to_ned(const Eigen::Vector4d& e);
/// Rotation body -> NED from Euler angles.
Eigen::Matrix3d rotation_body_to_ned(double phi, double theta, double psi);
/// Euler-angle rates from body rates: [phi_dot, theta_dot, psi_dot].
Eigen::Vector3d euler_rates(double phi, double theta, const Eigen::Vector3d& omega_B);

StateVec state_from_euler(const EulerStateVec& xe);
EulerStateVec euler_from_state(const StateVec& x);

}  // namespace ftcmc::model
