#pragma once
// NDO gain design by eq. 5: min over L1, L2 of ||eig(A) - lambda_desired||^2 + ||dcgain(A,B,C) - I||^2,
// A = [[L1, -I], [L2, 0]], B = [I; 0], C = [0, I], solved with NLopt over diagonal L1, L2 inside the
// stability region (l1 < 0 < l2).
#include <complex>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "observer/ndo.h"

namespace ftcmc::observer {

enum class EigenMatch {
  Polynomial,  ///< compare characteristic-polynomial coefficients per channel (smooth; default)
  Sorted       ///< compare eigenvalues sorted by (real, imag), as eq. 5 is written
};

struct NdoDesignRequest {
  /// Two desired eigenvalues per channel (p, q, r), e.g. {-4, -5} for each. Complex pairs allowed.
  std::vector<std::complex<double>> poles_per_channel = {{-4, 0}, {-5, 0}};
  EigenMatch match = EigenMatch::Polynomial;
  double tolerance = 1e-6;  ///< max |achieved - desired| eigenvalue distance accepted
};

struct NdoDesign {
  NdoGains gains;
  std::vector<std::complex<double>> eigenvalues;  ///< achieved, all six, sorted
  Eigen::Matrix3d dc_gain = Eigen::Matrix3d::Identity();
  double objective = 0;
  double max_eigen_error = 0;
};

/// The 6x6 error-system matrix of eq. 4 for diagonal gains.
Eigen::Matrix<double, 6, 6> ndo_error_matrix(const NdoGains& g);
/// DC gain -C A^-1 B of eq. 4 (from the disturbance to z2).
Eigen::Matrix3d ndo_dc_gain(const NdoGains& g);

/// Throws SolveError when the optimiser cannot reach the desired eigenvalues (e.g. unstable ones).
NdoDesign design_ndo(const NdoDesignRequest& req);

/// design_ndo, once per request in the process: the gains depend on the request alone, so every run
/// of a campaign (on any thread) that asks for the same poles shares one design. A request whose
/// design fails throws SolveError each time it is asked for.
std::shared_ptr<const NdoDesign> shared_ndo_design(const NdoDesignRequest& req);

}  // namespace ftcmc::observer
