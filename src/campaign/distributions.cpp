#include "campaign/distributions.h"

#include <boost/math/special_functions/erf.hpp>
#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "io/ini.h"
#include "util/units.h"

namespace ftcmc::campaign {

namespace {
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
}  // namespace

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
double normal_quantile(double u) {
  u = std::clamp(u, 1e-300, 1 - 1e-16);
  return -std::sqrt(2.0) * boost::math::erfc_inv(2 * u);
}

namespace {
constexpr double kLogSqrt2Pi = 0.91893853320467274178;  // log sqrt(2 pi)

double log_phi(double x) { return -0.5 * x * x - kLogSqrt2Pi; }

// log Q(x) = log P(Z > x), accurate far into the tail where Q underflows: erfc up to x = 35, then
// the asymptotic series Q(x) = phi(x)/x (1 - 1/x^2 + 3/x^4 - 15/x^6 + 105/x^8) (Abramowitz &
// Stegun 26.2.12), whose next term is below 3e-13 relative there.
double log_upper_tail(double x) {
  if (x < 35) return std::log(0.5 * std::erfc(x / std::sqrt(2.0)));
  const double r = 1 / (x * x);
  return log_phi(x) - std::log(x) + std::log1p(r * (-1 + r * (3 + r * (-15 + r * 105))));
}

// The x >= 0 with log Q(x) = L: erfc_inv where the probability is representable, then Newton steps
// on log Q (d/dx log Q = -phi/Q), which converge in a few steps from the asymptotic start.
double inverse_log_upper_tail(double L) {
  double x = L > -700 ? -normal_quantile(std::exp(L)) : std::sqrt(-2 * L - std::log(-4 * units::kPi * L));
  for (int i = 0; i < 50; ++i) {
    const double f = log_upper_tail(x) - L;
    const double step = f / std::exp(log_phi(x) - log_upper_tail(x));
    x += step;
    if (std::abs(step) <= 1e-15 * std::max(1.0, x)) break;
  }
  return x;
}

// Quantile u of the standard normal truncated to [a, b], a >= 0: inverse CDF in log space,
// log Q(x) = log Q(a) + log(1 - u (1 - Q(b)/Q(a))), so that a window 80 sigma out is sampled as
// correctly as one at the mean.
double truncated_upper_quantile(double a, double b, double u) {
  const double la = log_upper_tail(a), lb = std::isfinite(b) ? log_upper_tail(b) : -INFINITY;
  return inverse_log_upper_tail(la + std::log1p(-u * -std::expm1(lb - la)));
}

// E[X] and Var[X] of the standard normal truncated to [a, b], a >= 0, from the Mills ratios
// phi(x)/Q(x) computed in log space.
std::pair<double, double> truncated_upper_moments(double a, double b) {
  const double la = log_upper_tail(a), lb = log_upper_tail(b);
  const double Z = -std::expm1(lb - la);  // (Q(a) - Q(b)) / Q(a)
  const double pa = std::exp(log_phi(a) - la), pb = std::exp(log_phi(b) - la);  // phi / Q(a)
  const double t2 = (pa - pb) / Z;
  const double t1 = (a * pa - b * pb) / Z;
  return {t2, 1 + t1 - t2 * t2};
}
}  // namespace

double truncated_normal_quantile(double a, double b, double u) {
  if (a >= 0) return truncated_upper_quantile(a, b, u);
  if (b <= 0) return -truncated_upper_quantile(-b, -a, 1 - u);
  // The window holds the mode: plain CDF differences are accurate (Phi(b) >= 0.5).
  const double Fa = normal_cdf(a), Fb = normal_cdf(b);
  return normal_quantile(Fa + u * (Fb - Fa));
}

Distribution parse_distribution(const std::string& raw) {
  Distribution d;
  d.text = io::trim(raw);
  const auto open = d.text.find('(');
  if (open == std::string::npos || d.text.back() != ')')
    throw std::invalid_argument("expected a distribution such as uniform(a, b), got '" + d.text + "'");
  const std::string name = io::trim(d.text.substr(0, open));
  std::vector<std::string> args;
  std::string inner = d.text.substr(open + 1, d.text.size() - open - 2);
  for (std::size_t pos = 0;;) {
    const auto c = inner.find(',', pos);
    args.push_back(io::trim(inner.substr(pos, c == std::string::npos ? std::string::npos : c - pos)));
    if (c == std::string::npos) break;
    pos = c + 1;
  }
  auto nums = [&](std::size_t n) {
    if (args.size() != n) throw std::invalid_argument(name + "() takes " + std::to_string(n) + " numbers");
    for (const auto& a : args) {
      const auto v = io::parse_number(a);
      if (!v) throw std::invalid_argument("not a finite number in " + name + "(): '" + a + "'");
      d.p.push_back(*v);
    }
  };
  using K = Distribution::Kind;
  if (name == "uniform") {
    d.kind = K::Uniform;
    nums(2);
    if (!(d.p[1] > d.p[0])) throw std::invalid_argument("uniform(a, b) needs a < b");
  } else if (name == "normal") {
    d.kind = K::Normal;
    nums(2);
    if (!(d.p[1] > 0)) throw std::invalid_argument("normal(mu, sigma) needs sigma > 0");
  } else if (name == "truncnormal") {
    d.kind = K::TruncNormal;
    nums(4);
    if (!(d.p[1] > 0)) throw std::invalid_argument("truncnormal(mu, sigma, a, b) needs sigma > 0");
    if (!(d.p[3] > d.p[2])) throw std::invalid_argument("truncnormal(mu, sigma, a, b) needs a < b");
  } else if (name == "loguniform") {
    d.kind = K::LogUniform;
    nums(2);
    if (!(d.p[0] > 0 && d.p[1] > d.p[0])) throw std::invalid_argument("loguniform(a, b) needs 0 < a < b");
  } else if (name == "const") {
    d.kind = K::Const;
    if (args.size() != 1 || args[0].empty()) throw std::invalid_argument("const(v) takes one value");
    d.choices = args;
    d.numeric_choices = io::parse_number(args[0]).has_value();
    if (d.numeric_choices) d.p.push_back(*io::parse_number(args[0]));
  } else if (name == "choice") {
    d.kind = K::Choice;
    if (args.empty() || (args.size() == 1 && args[0].empty())) throw std::invalid_argument("choice() needs values");
    d.choices = args;
    // "value: weight" items: all weighted or none, weights > 0 summing to 1.
    std::size_t weighted = 0;
    for (const auto& a : args) weighted += a.find(':') != std::string::npos;
    if (weighted > 0 && weighted != args.size())
      throw std::invalid_argument("choice(): give every value a weight (value: p) or none");
    if (weighted > 0) {
      double sum = 0;
      for (std::size_t i = 0; i < args.size(); ++i) {
        const std::size_t c = args[i].rfind(':');
        const std::string value = io::trim(args[i].substr(0, c)), weight = io::trim(args[i].substr(c + 1));
        const auto w = io::parse_number(weight);
        if (!w || !(*w > 0) || *w > 1)
          throw std::invalid_argument("choice(): the weight of '" + value + "' must be a probability in (0, 1], not '" + weight + "'");
        d.choices[i] = value;
        d.weights.push_back(*w);
        sum += *w;
      }
      if (std::abs(sum - 1) > 1e-9) throw std::invalid_argument("choice(): the weights sum to " + io::format_number(sum) + ", not 1");
    }
    args = d.choices;
    for (std::size_t i = 0; i < args.size(); ++i) {
      if (args[i].empty()) throw std::invalid_argument("choice(): empty value at position " + std::to_string(i + 1));
      for (std::size_t j = 0; j < i; ++j)
        if (args[j] == args[i]) throw std::invalid_argument("choice(): '" + args[i] + "' is listed twice");
    }
    d.numeric_choices = std::all_of(args.begin(), args.end(), [](const std::string& a) { return io::parse_number(a).has_value(); });
    if (d.numeric_choices)
      for (const auto& a : args) d.p.push_back(*io::parse_number(a));
  } else {
    throw std::invalid_argument("unknown distribution '" + name +
                                "' (uniform, normal, truncnormal, loguniform, choice, const)");
  }
  return d;
}

double Distribution::value(double u) const {
  using K = Kind;
  switch (kind) {
    case K::Uniform: return p[0] + (p[1] - p[0]) * u;
    case K::Normal: return p[0] + p[1] * normal_quantile(u);
    case K::TruncNormal:
      return std::clamp(p[0] + p[1] * truncated_normal_quantile((p[2] - p[0]) / p[1], (p[3] - p[0]) / p[1], u), p[2], p[3]);
    case K::LogUniform: return std::exp(std::log(p[0]) + u * (std::log(p[1]) - std::log(p[0])));
    case K::Choice: {
      const std::size_t i = choice_index(u);
      return numeric_choices ? p[i] : static_cast<double>(i);
    }
    case K::Const: return numeric_choices ? p[0] : 0.0;
  }
  return 0;
}

double Distribution::coordinate(double v) const {
  using K = Kind;
  if (!std::isfinite(v)) throw std::invalid_argument("a value must be finite");
  constexpr double top = 1.0 - 1.1102230246251565e-16;  // the largest double below 1
  auto text_of = [](double x) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", x);
    return std::string(b);
  };
  switch (kind) {
    case K::Const:
      if (v != value(0.5)) throw std::invalid_argument(text_of(v) + " is not the constant " + text);
      return 0.5;
    case K::Choice: {
      double lo = 0;
      for (std::size_t i = 0; i < choices.size(); ++i) {
        const double w = choice_probability(i);
        if ((numeric_choices ? p[i] : static_cast<double>(i)) == v) return std::min(lo + w / 2, top);
        lo += w;
      }
      throw std::invalid_argument(text_of(v) + " is not a value of " + text + (numeric_choices ? "" : " (a word choice is given by its index)"));
    }
    default: break;
  }
  const double lo = value(0), hi = value(top);
  const double lower = kind == K::Normal ? -HUGE_VAL : kind == K::LogUniform || kind == K::Uniform ? p[0] : p[2];
  const double upper = kind == K::Normal ? HUGE_VAL : kind == K::LogUniform || kind == K::Uniform ? p[1] : p[3];
  if (v < lower || v > upper) throw std::invalid_argument(text_of(v) + " is outside the support of " + text);
  if (v <= lo) return 0;
  if (v >= hi) return top;
  // value is nondecreasing in u: bisect on the bit patterns of u (ordered as integers for u >= 0) for
  // the smallest u with value(u) >= v, then take it or its predecessor, whichever flies nearer v.
  std::uint64_t a = 0, b = std::bit_cast<std::uint64_t>(top);
  while (b - a > 1) {
    const std::uint64_t m = a + (b - a) / 2;
    if (value(std::bit_cast<double>(m)) >= v) b = m;
    else a = m;
  }
  const double ub = std::bit_cast<double>(b), ua = std::bit_cast<double>(a);
  return std::abs(value(ua) - v) < std::abs(value(ub) - v) ? ua : ub;
}

std::size_t Distribution::choice_index(double u) const {
  const std::size_t n = choices.size();
  if (weights.empty()) return std::min(n - 1, static_cast<std::size_t>(u * static_cast<double>(n)));
  double cum = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    cum += weights[i];
    if (u < cum) return i;
  }
  return n - 1;
}

double Distribution::choice_probability(std::size_t i) const {
  return weights.empty() ? 1.0 / static_cast<double>(choices.size()) : weights[i];
}

std::string Distribution::value_text(double u) const {
  if (kind == Kind::Choice && !numeric_choices) return choices[choice_index(u)];
  if (kind == Kind::Const && !numeric_choices) return choices[0];
  return num(value(u));
}

std::vector<std::string> Distribution::probe_values() const {
  using K = Kind;
  switch (kind) {
    case K::Uniform:
    case K::LogUniform: return {num(p[0]), num(p[1])};
    case K::TruncNormal: return {num(p[2]), num(p[3])};
    case K::Normal: return {num(p[0] - 6 * p[1]), num(p[0] + 6 * p[1])};
    case K::Choice:
    case K::Const: return choices;
  }
  return {};
}

std::pair<double, double> Distribution::truncated_moments() const {
  const double a = (p[2] - p[0]) / p[1], b = (p[3] - p[0]) / p[1];
  if (a >= 0) return truncated_upper_moments(a, b);
  if (b <= 0) {
    const auto [m, v] = truncated_upper_moments(-b, -a);
    return {-m, v};
  }
  const double Z = normal_cdf(b) - normal_cdf(a);
  const double phia = std::exp(log_phi(a)), phib = std::exp(log_phi(b));
  const double t1 = (a * phia - b * phib) / Z, t2 = (phia - phib) / Z;
  return {t2, 1 + t1 - t2 * t2};
}

double Distribution::mean() const {
  using K = Kind;
  switch (kind) {
    case K::Uniform: return 0.5 * (p[0] + p[1]);
    case K::Normal: return p[0];
    case K::TruncNormal: return p[0] + p[1] * truncated_moments().first;
    case K::LogUniform: return (p[1] - p[0]) / (std::log(p[1]) - std::log(p[0]));
    case K::Choice: {
      double s = 0;
      for (std::size_t i = 0; i < choices.size(); ++i) s += choice_probability(i) * (numeric_choices ? p[i] : static_cast<double>(i));
      return s;
    }
    case K::Const: return numeric_choices ? p[0] : 0.0;
  }
  return 0;
}

double Distribution::variance() const {
  using K = Kind;
  switch (kind) {
    case K::Uniform: return std::pow(p[1] - p[0], 2) / 12;
    case K::Normal: return p[1] * p[1];
    case K::TruncNormal: return p[1] * p[1] * truncated_moments().second;
    case K::LogUniform: {
      const double L = std::log(p[1]) - std::log(p[0]);
      const double m = (p[1] - p[0]) / L;
      return (p[1] * p[1] - p[0] * p[0]) / (2 * L) - m * m;
    }
    case K::Choice: {
      const double m = mean();
      double s = 0;
      for (std::size_t i = 0; i < choices.size(); ++i)
        s += choice_probability(i) * std::pow((numeric_choices ? p[i] : static_cast<double>(i)) - m, 2);
      return s;
    }
    case K::Const: return 0;
  }
  return 0;
}

}  // namespace ftcmc::campaign
