#include "stats/sensitivity.h"

// HSIC cost, measured (g++ 12 -O2, no -march, one core of a shared 2-core machine):
// - Exact V-statistic (hsic_exact, all n^2/2 pairs, O(n) memory): 0.37 s at n = 10^4 on an idle core,
//   0.55 s under load. A permutation test with it would cost P times that: ~6-9 min for P = 1000.
// - Low-rank (hsic_index, tolerance 1e-10): ranks 12-13 for U(-pi, pi), 18-20 for a normal, 25-39 for a
//   lognormal(0, 1.5) input, 20-22 for the Ishigami output; exactly c for c classes. Against the exact
//   value: relative error <= 1.7e-9 at n = 2000 and <= 6.6e-9 at n = 10^4 over Gaussian/categorical
//   pairings, the largest for pairs with HSIC ~1e-6; within error_bound in every case.
// - n = 10^4, P = 1000, one pair: Ishigami x1 vs y (ranks 12 x 21) 0.41 s idle / 0.62 s loaded; x vs a
//   0/1 failure flag 0.08-0.14 s; lognormal x (rank 39) 1.2-1.9 s. Factorisation alone 0.03 s. Peak
//   memory added: 5.5 MB (ranks 12 x 21), 9.7 MB (39 x 21), i.e. the n x (r_x + r_y + r_x) doubles of
//   the two centred factors and the gathered permuted factor, plus the factorisation's columns.
// - Tolerance 1e-6 instead of 1e-10 lowers the ranks to 9 x 15 but saves only ~20 % of the time (it does
//   not scale with r_x r_y; the shuffles alone take ~0.08 s) for errors ~1e-5 relative: 1e-10 is the default.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "util/rng.h"

namespace ftcmc::stats {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

long count_nonfinite(const std::vector<double>& v) {
  return static_cast<long>(std::count_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }));
}

/// Type-7 quantile of sorted values (linear interpolation between order statistics).
double sorted_quantile(const std::vector<double>& v, double p) {
  if (v.empty()) return kNaN;
  const double h = static_cast<double>(v.size() - 1) * p;
  const auto i = static_cast<std::size_t>(std::floor(h));
  const std::size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (h - static_cast<double>(i)) * (v[j] - v[i]);
}

// ---- Sobol' ----

struct SobolEstimate {
  bool degenerate = false;
  double mean = 0, variance = 0;
  std::vector<double> S, ST;
};

/// Indices from base points weighted by w[k] (how often k was drawn; all 1 for the sample itself).
SobolEstimate estimate(const std::vector<double>& fA, const std::vector<double>& fB,
                       const std::vector<std::vector<double>>& fAB, const std::vector<int>& w) {
  const std::size_t N = fA.size(), d = fAB.size();
  SobolEstimate e;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
  for (std::size_t k = 0; k < N; ++k) {
    if (w[k] == 0) continue;
    lo = std::min({lo, fA[k], fB[k]});
    hi = std::max({hi, fA[k], fB[k]});
    sum += w[k] * (fA[k] + fB[k]);
  }
  // Tested on the values, not on V == 0: the mean of equal values need not round to that value.
  if (!(hi > lo)) {
    e.degenerate = true;
    return e;
  }
  const double n = static_cast<double>(N);
  e.mean = sum / (2 * n);
  double ss = 0;
  for (std::size_t k = 0; k < N; ++k) {
    const double a = fA[k] - e.mean, b = fB[k] - e.mean;
    ss += w[k] * (a * a + b * b);
  }
  e.variance = ss / (2 * n);
  e.S.resize(d);
  e.ST.resize(d);
  for (std::size_t i = 0; i < d; ++i) {
    const auto& fi = fAB[i];
    double s = 0, st = 0;
    for (std::size_t k = 0; k < N; ++k) {
      const double diff = fi[k] - fA[k];
      s += w[k] * fB[k] * diff;
      st += w[k] * diff * diff;
    }
    e.S[i] = s / n / e.variance;
    e.ST[i] = st / (2 * n) / e.variance;
  }
  return e;
}

// ---- HSIC ----

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kMaxRank = 200;  // Gaussian factor (a lognormal(0, 1.5) input needs 39 at 1e-10)
constexpr std::size_t kMaxClasses = 1024;  // categorical: a contingency table of kMaxClasses^2 at most

/// One variable's kernel, ready for HSIC: the centred factor H G (Gaussian) or class labels (categorical).
struct KernelFactor {
  bool categorical = false;
  RowMatrix C;                     ///< Gaussian: H G, n x r
  std::vector<int> label;          ///< categorical: class 0..c-1 of each sample
  std::vector<double> class_size;  ///< categorical: n_a
  double residual = 0;             ///< tr(K - G G^T) / n
  int rank() const { return categorical ? static_cast<int>(class_size.size()) : static_cast<int>(C.cols()); }
};

void check_column(const std::vector<double>& v, KernelKind kind, const char* name) {
  if (const long bad = count_nonfinite(v); bad > 0)
    throw std::invalid_argument(std::string("hsic: ") + name + " has " + std::to_string(bad) +
                                " non-finite values (decide how to treat them before the analysis)");
  if (kind == KernelKind::Categorical) {
    const long bad = static_cast<long>(std::count_if(v.begin(), v.end(), [](double x) { return x != std::round(x); }));
    if (bad > 0)
      throw std::invalid_argument(std::string("hsic: categorical ") + name + " has " + std::to_string(bad) +
                                  " non-integer values");
  }
}

/// Values centred and scaled by their sample standard deviation (all 0 for a constant variable: kernel 1
/// everywhere).
std::vector<double> standardised(const std::vector<double>& x) {
  const double n = static_cast<double>(x.size());
  double m = 0;
  for (double v : x) m += v;
  m /= n;
  double ss = 0;
  for (double v : x) ss += (v - m) * (v - m);
  const double sd = std::sqrt(ss / (n - 1));
  std::vector<double> z(x.size(), 0.0);
  const auto [lo, hi] = std::minmax_element(x.begin(), x.end());
  if (*hi > *lo && sd > 0)
    for (std::size_t i = 0; i < x.size(); ++i) z[i] = (x[i] - m) / sd;
  return z;
}

/// Class labels 0..c-1 in increasing order of the codes.
std::vector<int> class_labels(const std::vector<double>& x, std::vector<double>& class_size) {
  std::vector<double> codes(x);
  std::sort(codes.begin(), codes.end());
  codes.erase(std::unique(codes.begin(), codes.end()), codes.end());
  if (codes.size() > kMaxClasses)
    throw std::invalid_argument("hsic: a categorical variable has " + std::to_string(codes.size()) +
                                " classes (at most " + std::to_string(kMaxClasses) +
                                "; use a Gaussian kernel for a near-continuous variable)");
  std::vector<int> label(x.size());
  class_size.assign(codes.size(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) {
    label[i] = static_cast<int>(std::lower_bound(codes.begin(), codes.end(), x[i]) - codes.begin());
    class_size[label[i]] += 1;
  }
  return label;
}

/// Pivoted incomplete Cholesky of the Gaussian kernel matrix (Fine & Scheinberg 2001; Bach & Jordan 2002,
/// "Kernel independent component analysis", JMLR 3): greedy pivot on the largest residual diagonal, stop when the mean residual
/// diagonal is <= tol. The residual is positive semi-definite, so its trace bounds the error.
KernelFactor gaussian_factor(const std::vector<double>& x, double tol) {
  const std::vector<double> z = standardised(x);
  const std::size_t n = z.size();
  std::vector<double> diag(n, 1.0);  // residual diagonal; k(x, x) = 1
  std::vector<std::vector<double>> cols;
  double trace = static_cast<double>(n);
  const std::size_t max_rank = std::min<std::size_t>(kMaxRank, n);
  while (cols.size() < max_rank && trace / static_cast<double>(n) > tol) {
    const std::size_t p = static_cast<std::size_t>(std::max_element(diag.begin(), diag.end()) - diag.begin());
    const double dp = diag[p];
    if (!(dp > 0)) break;
    std::vector<double> g(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double u = z[i] - z[p];
      g[i] = std::exp(-0.5 * u * u);
    }
    for (const auto& c : cols) {
      const double cp = c[p];
      for (std::size_t i = 0; i < n; ++i) g[i] -= c[i] * cp;
    }
    const double s = std::sqrt(dp), inv = 1.0 / s;
    trace = 0;
    for (std::size_t i = 0; i < n; ++i) {
      g[i] *= inv;
      diag[i] = std::max(0.0, diag[i] - g[i] * g[i]);
      trace += diag[i];
    }
    g[p] = s;
    trace -= diag[p];
    diag[p] = 0;
    cols.push_back(std::move(g));
  }
  KernelFactor f;
  f.residual = trace / static_cast<double>(n);
  f.C.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t j = 0; j < cols.size(); ++j) {
    double mean = 0;
    for (double v : cols[j]) mean += v;
    mean /= static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) f.C(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = cols[j][i] - mean;
  }
  return f;
}

KernelFactor make_factor(const std::vector<double>& x, KernelKind kind, double tol) {
  if (kind == KernelKind::Gaussian) return gaussian_factor(x, tol);
  KernelFactor f;
  f.categorical = true;
  f.label = class_labels(x, f.class_size);
  return f;
}

/// ||(H G_x)^T P (H G_y)||_F^2 for the permutation P pairing sample perm[j] of x with sample j of y,
/// i.e. n^2 HSIC of the permuted sample. A categorical variable enters by its labels: with C the centred
/// indicator matrix, C^T P B sums the rows of B by class (the columns of a centred B sum to 0).
class CrossNorm {
 public:
  CrossNorm(const KernelFactor& x, const KernelFactor& y) : x_(x), y_(y) {
    if (!x.categorical && !y.categorical) gathered_.resize(x.C.rows(), x.C.cols());
    const int rows = x.rank(), cols = y.rank();
    if (x.categorical || y.categorical) table_.resize(x.categorical ? rows : cols, x.categorical ? cols : rows);
  }

  double operator()(const std::vector<int>& perm) {
    const std::size_t n = perm.size();
    if (!x_.categorical && !y_.categorical) {
      for (std::size_t j = 0; j < n; ++j) gathered_.row(static_cast<Eigen::Index>(j)) = x_.C.row(perm[j]);
      return (gathered_.transpose() * y_.C).squaredNorm();
    }
    table_.setZero();
    if (x_.categorical && y_.categorical) {
      // Contingency table T minus its expectation under independence, n_a n_b / n.
      for (std::size_t j = 0; j < n; ++j) table_(x_.label[perm[j]], y_.label[j]) += 1;
      const double nd = static_cast<double>(n);
      for (Eigen::Index a = 0; a < table_.rows(); ++a)
        for (Eigen::Index b = 0; b < table_.cols(); ++b) table_(a, b) -= x_.class_size[a] * y_.class_size[b] / nd;
    } else if (x_.categorical) {
      for (std::size_t j = 0; j < n; ++j) table_.row(x_.label[perm[j]]) += y_.C.row(static_cast<Eigen::Index>(j));
    } else {
      for (std::size_t j = 0; j < n; ++j) table_.row(y_.label[j]) += x_.C.row(perm[j]);
    }
    return table_.squaredNorm();
  }

 private:
  const KernelFactor& x_;
  const KernelFactor& y_;
  RowMatrix gathered_, table_;
};

/// n^2 HSIC(X, X).
double self_norm(const KernelFactor& f, std::size_t n) {
  if (!f.categorical) return (f.C.transpose() * f.C).squaredNorm();
  // C^T C = diag(n_a) - n_a n_b / n.
  const double nd = static_cast<double>(n);
  double s = 0;
  for (std::size_t a = 0; a < f.class_size.size(); ++a)
    for (std::size_t b = 0; b < f.class_size.size(); ++b) {
      const double v = (a == b ? f.class_size[a] : 0.0) - f.class_size[a] * f.class_size[b] / nd;
      s += v * v;
    }
  return s;
}

void check_pair(const std::vector<double>& x, KernelKind kx, const std::vector<double>& y, KernelKind ky) {
  if (x.size() != y.size())
    throw std::invalid_argument("hsic: x has " + std::to_string(x.size()) + " values, y " + std::to_string(y.size()));
  if (x.size() < 2) throw std::invalid_argument("hsic: needs at least 2 samples");
  check_column(x, kx, "x");
  check_column(y, ky, "y");
}

}  // namespace

// ---------------------------------------------------------------------------------------------------

Eigen::MatrixXd saltelli_design(const Eigen::MatrixXd& base) {
  if (base.cols() % 2 != 0 || base.cols() == 0)
    throw std::invalid_argument("saltelli_design: base points need 2d coordinates, got " + std::to_string(base.cols()));
  const Eigen::Index N = base.rows(), d = base.cols() / 2;
  Eigen::MatrixXd rows(N * (d + 2), d);
  const auto A = base.leftCols(d), B = base.rightCols(d);
  rows.topRows(N) = A;
  rows.middleRows(N, N) = B;
  for (Eigen::Index i = 0; i < d; ++i) {
    auto ab = rows.middleRows((2 + i) * N, N);
    ab = A;
    ab.col(i) = B.col(i);
  }
  return rows;
}

Eigen::MatrixXd saltelli_design(long base_points, int dims, FunctionRef<std::vector<double>(std::uint64_t)> point) {
  if (base_points < 1 || dims < 1) throw std::invalid_argument("saltelli_design: needs N >= 1 and d >= 1");
  Eigen::MatrixXd base(base_points, 2 * dims);
  for (long k = 0; k < base_points; ++k) {
    const std::vector<double> u = point(static_cast<std::uint64_t>(k));
    if (u.size() != 2 * static_cast<std::size_t>(dims))
      throw std::invalid_argument("saltelli_design: point " + std::to_string(k) + " has " + std::to_string(u.size()) +
                                  " coordinates, expected " + std::to_string(2 * dims));
    for (int j = 0; j < 2 * dims; ++j) base(k, j) = u[j];
  }
  return saltelli_design(base);
}

SaltelliOutputs split_saltelli_outputs(const std::vector<double>& f, int dims) {
  const std::size_t blocks = static_cast<std::size_t>(dims) + 2;
  if (dims < 1 || f.empty() || f.size() % blocks != 0)
    throw std::invalid_argument("split_saltelli_outputs: " + std::to_string(f.size()) +
                                " outputs are not N (d + 2) with d = " + std::to_string(dims));
  const std::size_t N = f.size() / blocks;
  SaltelliOutputs s;
  s.fA.assign(f.begin(), f.begin() + N);
  s.fB.assign(f.begin() + N, f.begin() + 2 * N);
  s.fAB.resize(dims);
  for (std::size_t i = 0; i < s.fAB.size(); ++i) s.fAB[i].assign(f.begin() + (2 + i) * N, f.begin() + (3 + i) * N);
  return s;
}

SobolResult sobol_indices(const std::vector<double>& fA, const std::vector<double>& fB,
                          const std::vector<std::vector<double>>& fAB, int bootstrap, std::uint64_t seed,
                          double confidence) {
  const std::size_t N = fA.size(), d = fAB.size();
  if (N < 2) throw std::invalid_argument("sobol_indices: needs at least 2 base points");
  if (d < 1) throw std::invalid_argument("sobol_indices: needs at least one input (fAB is empty)");
  if (fB.size() != N) throw std::invalid_argument("sobol_indices: fA and fB differ in size");
  for (std::size_t i = 0; i < d; ++i)
    if (fAB[i].size() != N)
      throw std::invalid_argument("sobol_indices: fAB[" + std::to_string(i) + "] has " + std::to_string(fAB[i].size()) +
                                  " values, expected " + std::to_string(N));
  if (bootstrap < 0) throw std::invalid_argument("sobol_indices: bootstrap must be >= 0");
  if (!(confidence > 0 && confidence < 1)) throw std::invalid_argument("sobol_indices: confidence must be in (0, 1)");
  long bad = count_nonfinite(fA) + count_nonfinite(fB);
  for (const auto& v : fAB) bad += count_nonfinite(v);
  if (bad > 0)
    throw std::invalid_argument("sobol_indices: " + std::to_string(bad) +
                                " non-finite output values (decide how to treat failed runs before the analysis)");

  SobolResult r;
  r.base_points = static_cast<long>(N);
  r.bootstrap = bootstrap;
  r.confidence = confidence;
  r.indices.assign(d, SobolIndex{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN});
  std::vector<int> w(N, 1);
  const SobolEstimate e = estimate(fA, fB, fAB, w);
  r.mean = e.degenerate ? fA[0] : e.mean;
  r.variance = e.variance;
  if (e.degenerate) {
    r.degenerate = true;
    return r;
  }
  for (std::size_t i = 0; i < d; ++i) {
    r.indices[i].S = e.S[i];
    r.indices[i].ST = e.ST[i];
  }
  if (bootstrap == 0) return r;

  // Percentile bootstrap over the base points (Archer, Saltelli & Sobol' 1997): each resample is N
  // draws with replacement, kept as multiplicities so the sums run over k in order.
  Rng rng(seed, 0, "sobol-bootstrap");
  std::vector<std::vector<double>> S(d), ST(d);
  for (auto& v : S) v.reserve(bootstrap);
  for (auto& v : ST) v.reserve(bootstrap);
  for (int b = 0; b < bootstrap; ++b) {
    std::fill(w.begin(), w.end(), 0);
    for (std::size_t k = 0; k < N; ++k) ++w[rng.next() % N];
    const SobolEstimate eb = estimate(fA, fB, fAB, w);
    if (eb.degenerate) {
      ++r.degenerate_resamples;
      continue;
    }
    for (std::size_t i = 0; i < d; ++i) {
      S[i].push_back(eb.S[i]);
      ST[i].push_back(eb.ST[i]);
    }
  }
  const double lo = (1 - confidence) / 2, hi = 1 - lo;
  for (std::size_t i = 0; i < d; ++i) {
    std::sort(S[i].begin(), S[i].end());
    std::sort(ST[i].begin(), ST[i].end());
    r.indices[i].S_low = sorted_quantile(S[i], lo);
    r.indices[i].S_high = sorted_quantile(S[i], hi);
    r.indices[i].ST_low = sorted_quantile(ST[i], lo);
    r.indices[i].ST_high = sorted_quantile(ST[i], hi);
  }
  return r;
}

HsicResult hsic_index(const std::vector<double>& x, KernelKind kx, const std::vector<double>& y, KernelKind ky,
                      int permutations, std::uint64_t seed, double tolerance) {
  check_pair(x, kx, y, ky);
  if (permutations < 0) throw std::invalid_argument("hsic_index: permutations must be >= 0");
  if (!(tolerance > 0)) throw std::invalid_argument("hsic_index: tolerance must be > 0");
  const std::size_t n = x.size();
  const double n2 = static_cast<double>(n) * static_cast<double>(n);
  const KernelFactor fx = make_factor(x, kx, tolerance), fy = make_factor(y, ky, tolerance);

  HsicResult r;
  r.permutations = permutations;
  r.rank_x = fx.rank();
  r.rank_y = fy.rank();
  r.error_bound = fx.residual + fy.residual;
  CrossNorm cross(fx, fy);
  std::vector<int> perm(n);
  for (std::size_t i = 0; i < n; ++i) perm[i] = static_cast<int>(i);
  const double obs = cross(perm);  // same arithmetic as the permuted values, so ties compare exactly
  r.hsic = obs / n2;
  const double scale = std::sqrt(self_norm(fx, n) * self_norm(fy, n));
  if (!(scale > 0)) {
    r.degenerate = true;
    r.r2 = kNaN;
    return r;
  }
  r.r2 = obs / scale;
  if (permutations == 0) return r;

  // Equal within rounding counts as >= (conservative): a categorical pair has many permutations giving
  // the same contingency table, summed in another order.
  const double threshold = obs - 1e-12 * scale;
  Rng rng(seed, 0, "hsic-permutation");
  long exceed = 0;
  for (int p = 0; p < permutations; ++p) {
    for (std::size_t i = n; i > 1; --i) std::swap(perm[i - 1], perm[rng.next() % i]);  // Fisher-Yates
    if (cross(perm) >= threshold) ++exceed;
  }
  r.p_value = static_cast<double>(1 + exceed) / static_cast<double>(1 + permutations);
  return r;
}

double hsic_exact(const std::vector<double>& x, KernelKind kx, const std::vector<double>& y, KernelKind ky) {
  check_pair(x, kx, y, ky);
  const std::size_t n = x.size();
  const std::vector<double> zx = kx == KernelKind::Gaussian ? standardised(x) : x;
  const std::vector<double> zy = ky == KernelKind::Gaussian ? standardised(y) : y;
  auto kernel = [](KernelKind kind, double a, double b) {
    if (kind == KernelKind::Categorical) return a == b ? 1.0 : 0.0;
    const double u = a - b;
    return std::exp(-0.5 * u * u);
  };
  // (1/n^2) sum K_ij L_ij - (2/n^3) sum_i (sum_j K_ij)(sum_j L_ij) + (1/n^4)(sum K)(sum L), from the upper
  // triangle (both kernels are symmetric with unit diagonal).
  std::vector<double> rowK(n, 1.0), rowL(n, 1.0);
  double sumKL = static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    double ri = 0, li = 0, kl = 0;
    for (std::size_t j = i + 1; j < n; ++j) {
      const double k = kernel(kx, zx[i], zx[j]), l = kernel(ky, zy[i], zy[j]);
      ri += k;
      li += l;
      kl += k * l;
      rowK[j] += k;
      rowL[j] += l;
    }
    rowK[i] += ri;
    rowL[i] += li;
    sumKL += 2 * kl;
  }
  double sumK = 0, sumL = 0, cross = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sumK += rowK[i];
    sumL += rowL[i];
    cross += rowK[i] * rowL[i];
  }
  const double nd = static_cast<double>(n);
  return sumKL / (nd * nd) - 2 * cross / (nd * nd * nd) + sumK / (nd * nd) * (sumL / (nd * nd));
}

}  // namespace ftcmc::stats
