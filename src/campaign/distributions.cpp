#include "campaign/distributions.h"

#include <boost/math/special_functions/erf.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "io/ini.h"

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
    case K::TruncNormal: {
      const double a = normal_cdf((p[2] - p[0]) / p[1]), b = normal_cdf((p[3] - p[0]) / p[1]);
      return std::clamp(p[0] + p[1] * normal_quantile(a + u * (b - a)), p[2], p[3]);
    }
    case K::LogUniform: return std::exp(std::log(p[0]) + u * (std::log(p[1]) - std::log(p[0])));
    case K::Choice: {
      const std::size_t i = std::min(choices.size() - 1, static_cast<std::size_t>(u * choices.size()));
      return numeric_choices ? p[i] : static_cast<double>(i);
    }
    case K::Const: return numeric_choices ? p[0] : 0.0;
  }
  return 0;
}

std::string Distribution::value_text(double u) const {
  if (kind == Kind::Choice && !numeric_choices)
    return choices[std::min(choices.size() - 1, static_cast<std::size_t>(u * choices.size()))];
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

double Distribution::mean() const {
  using K = Kind;
  switch (kind) {
    case K::Uniform: return 0.5 * (p[0] + p[1]);
    case K::Normal: return p[0];
    case K::TruncNormal: {
      const double a = (p[2] - p[0]) / p[1], b = (p[3] - p[0]) / p[1];
      const double Z = normal_cdf(b) - normal_cdf(a);
      const double phia = std::exp(-a * a / 2) / std::sqrt(2 * M_PI), phib = std::exp(-b * b / 2) / std::sqrt(2 * M_PI);
      return p[0] + p[1] * (phia - phib) / Z;
    }
    case K::LogUniform: return (p[1] - p[0]) / (std::log(p[1]) - std::log(p[0]));
    case K::Choice: {
      double s = 0;
      for (std::size_t i = 0; i < choices.size(); ++i) s += numeric_choices ? p[i] : static_cast<double>(i);
      return s / choices.size();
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
    case K::TruncNormal: {
      const double a = (p[2] - p[0]) / p[1], b = (p[3] - p[0]) / p[1];
      const double Z = normal_cdf(b) - normal_cdf(a);
      const double phia = std::exp(-a * a / 2) / std::sqrt(2 * M_PI), phib = std::exp(-b * b / 2) / std::sqrt(2 * M_PI);
      const double t1 = (a * phia - b * phib) / Z, t2 = (phia - phib) / Z;
      return p[1] * p[1] * (1 + t1 - t2 * t2);
    }
    case K::LogUniform: {
      const double L = std::log(p[1]) - std::log(p[0]);
      const double m = (p[1] - p[0]) / L;
      return (p[1] * p[1] - p[0] * p[0]) / (2 * L) - m * m;
    }
    case K::Choice: {
      const double m = mean();
      double s = 0;
      for (std::size_t i = 0; i < choices.size(); ++i) s += std::pow((numeric_choices ? p[i] : static_cast<double>(i)) - m, 2);
      return s / choices.size();
    }
    case K::Const: return 0;
  }
  return 0;
}

}  // namespace ftcmc::campaign
