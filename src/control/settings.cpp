#include "control/settings.h"

#include <complex>

#include "util/error.h"

namespace ftcmc::control {

Eigen::Vector3d vec3_or(io::IniReader& r, const std::string& key, const Eigen::Vector3d& fallback, double scale) {
  if (!r.has(key)) return fallback;
  const std::vector<double> v = r.numbers(key);
  if (v.size() == 1) return Eigen::Vector3d::Constant(v[0] * scale);
  if (v.size() != 3) r.fail(key, "expected one number or three comma-separated numbers");
  return Eigen::Vector3d(v[0] * scale, v[1] * scale, v[2] * scale);
}

NdiSettings read_ndi_settings(io::IniReader& r) {
  NdiSettings s;
  s.gains.lambda_Phi = vec3_or(r, "controller.lambda_phi", s.gains.lambda_Phi);
  s.gains.lambda_omega = vec3_or(r, "controller.lambda_omega", s.gains.lambda_omega);
  if ((s.gains.lambda_Phi.array() <= 0).any() || (s.gains.lambda_Phi.array() > 1e4).any()) r.fail("controller.lambda_phi", "gains must be in (0, 1e4]");
  if ((s.gains.lambda_omega.array() <= 0).any() || (s.gains.lambda_omega.array() > 1e4).any())
    r.fail("controller.lambda_omega", "gains must be in (0, 1e4]");
  s.omega_c_dot_feedforward = r.boolean_or("controller.omega_c_dot_feedforward", false);
  s.omega_c_dot_tau_s = r.number_in_or("controller.omega_c_dot_tau", 0, 1e3, s.omega_c_dot_tau_s);
  return s;
}

AirspeedHoldGains read_airspeed_hold(io::IniReader& r) {
  AirspeedHoldGains g;
  g.kp = r.number_in_or("airspeed.kp", 0, 1e3, g.kp);
  g.ki = r.number_in_or("airspeed.ki", 0, 1e3, g.ki);
  return g;
}

RbfParams read_rbf(io::IniReader& r) {
  RbfParams b;
  b.law = r.choice_or("rbf.law", {"stable", "paper_printed"}, "stable") == "stable" ? RbfLaw::Stable : RbfLaw::PaperPrinted;
  b.input = r.choice_or("rbf.input", {"command", "command_rate"}, "command") == "command" ? RbfInput::Command : RbfInput::CommandRate;
  // The kernel count is centres^dims (+1): bounding centres first keeps that product small. On the
  // two-dimensional input the default is 5 centres (26 kernels), the most that fit.
  if (b.input == RbfInput::CommandRate) b.centres = 5;
  b.centres = static_cast<int>(r.integer_or("rbf.centres", 1, kMaxRbfFeatures, b.centres));
  b.centre_min = r.number_in_or("rbf.centre_min", -1e3, 1e3, b.centre_min);
  b.centre_max = r.number_in_or("rbf.centre_max", -1e3, 1e3, b.centre_max);
  if (!(b.centre_max >= b.centre_min)) r.fail("rbf.centre_max", "must be >= centre_min");
  b.width = r.positive_upto_or("rbf.width", 1e3, b.width);
  b.rate_scale_rad_s = r.positive_upto_or("rbf.rate_scale", 1e3, b.rate_scale_rad_s);
  b.constant_unit = r.boolean_or("rbf.constant_unit", b.constant_unit);
  if (b.features() > kMaxRbfFeatures) {
    RbfParams most = b;
    while (most.centres > 1 && most.features() > kMaxRbfFeatures) --most.centres;
    const std::string why = std::to_string(b.centres) + " centres make " + std::to_string(b.features()) + " kernels per surface (" +
                            (b.input == RbfInput::CommandRate ? "centres^2 on rbf.input = command_rate" : "one per centre") +
                            (b.constant_unit ? ", + 1 for rbf.constant_unit" : "") + "), above the " + std::to_string(kMaxRbfFeatures) +
                            " allowed: at most " + std::to_string(most.centres) + " centres here";
    r.fail(r.has("rbf.centres") ? "rbf.centres" : "rbf.constant_unit", why);
  }
  b.gamma = vec3_or(r, "rbf.gamma", b.gamma);
  if ((b.gamma.array() < 0).any() || (b.gamma.array() > 1e6).any()) r.fail("rbf.gamma", "adaptation gains must be in [0, 1e6]");
  const std::string mod = r.choice_or("rbf.modification", {"none", "sigma", "e"}, "sigma");
  b.modification = mod == "sigma" ? RbfModification::Sigma : mod == "e" ? RbfModification::E : RbfModification::None;
  b.sigma = r.number_in_or("rbf.sigma", 0, 1e6, b.sigma);
  b.e_mod = r.number_in_or("rbf.e_mod", 0, 1e6, b.e_mod);
  b.projection_bound = r.number_in_or("rbf.projection_bound", 0, 1e3, b.projection_bound);
  return b;
}

namespace {
std::complex<double> parse_complex(const std::string& text, io::IniReader& r, const std::string& key) {
  std::string s = io::trim(text);
  if (s.empty()) r.fail(key, "empty eigenvalue");
  if (s.back() != 'j' && s.back() != 'i') {
    const auto v = io::parse_number(s);
    if (!v) r.fail(key, "not a number: '" + s + "'");
    return {*v, 0.0};
  }
  s.pop_back();
  // split "a+b" / "a-b" at the last sign that is not an exponent's or the leading one
  std::size_t pos = std::string::npos;
  for (std::size_t i = s.size(); i-- > 1;)
    if ((s[i] == '+' || s[i] == '-') && s[i - 1] != 'e' && s[i - 1] != 'E') {
      pos = i;
      break;
    }
  const auto re = pos == std::string::npos ? std::optional<double>(0.0) : io::parse_number(s.substr(0, pos));
  const auto im = io::parse_number(pos == std::string::npos ? s : s.substr(pos));
  if (!re || !im) r.fail(key, "not a complex number: '" + text + "'");
  return {*re, *im};
}
}  // namespace

observer::NdoDesignRequest read_ndo_request(io::IniReader& r) {
  observer::NdoDesignRequest n;
  if (r.has("ndo.poles")) {
    const auto parts = io::split_list(r.string("ndo.poles"));
    if (parts.size() != 2) r.fail("ndo.poles", "give two eigenvalues per channel, e.g. -4, -5 or -4+2j, -4-2j");
    n.poles_per_channel = {parse_complex(parts[0], r, "ndo.poles"), parse_complex(parts[1], r, "ndo.poles")};
    for (const auto& p : n.poles_per_channel)
      if (std::abs(p) > 1e4) r.fail("ndo.poles", "eigenvalues must be within 1e4 of the origin");
  }
  n.match = r.choice_or("ndo.match", {"polynomial", "sorted"}, "polynomial") == "polynomial" ? observer::EigenMatch::Polynomial
                                                                                              : observer::EigenMatch::Sorted;
  n.tolerance = r.positive_upto_or("ndo.tolerance", 1.0, n.tolerance);
  return n;
}

}  // namespace ftcmc::control
