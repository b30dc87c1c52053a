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

namespace {

using io::IniReader;
using Key = const std::string&;

// [controller]: the NDI loops and the optional feed-forward of the differenced rate command.
const Setting<NdiSettings> kNdi[] = {
    {"controller.lambda_phi", "1/s", false, [](IniReader& r, Key k, NdiSettings& s) {
       s.gains.lambda_Phi = vec3_or(r, k, s.gains.lambda_Phi);
       if ((s.gains.lambda_Phi.array() <= 0).any() || (s.gains.lambda_Phi.array() > 1e4).any()) r.fail(k, "gains must be in (0, 1e4]");
     }},
    {"controller.lambda_omega", "1/s", false, [](IniReader& r, Key k, NdiSettings& s) {
       s.gains.lambda_omega = vec3_or(r, k, s.gains.lambda_omega);
       if ((s.gains.lambda_omega.array() <= 0).any() || (s.gains.lambda_omega.array() > 1e4).any()) r.fail(k, "gains must be in (0, 1e4]");
     }},
    {"controller.omega_c_dot_feedforward", "", false, [](IniReader& r, Key k, NdiSettings& s) { s.omega_c_dot_feedforward = r.boolean_or(k, false); }},
    {"controller.omega_c_dot_tau", "s", false,
     [](IniReader& r, Key k, NdiSettings& s) { s.omega_c_dot_tau_s = r.number_in_or(k, 0, 1e3, s.omega_c_dot_tau_s); }},
};

// [airspeed]: the throttle PI.
const Setting<AirspeedHoldGains> kAirspeed[] = {
    {"airspeed.kp", "1/(m/s)", false, [](IniReader& r, Key k, AirspeedHoldGains& g) { g.kp = r.number_in_or(k, 0, 1e3, g.kp); }},
    {"airspeed.ki", "1/m", false, [](IniReader& r, Key k, AirspeedHoldGains& g) { g.ki = r.number_in_or(k, 0, 1e3, g.ki); }},
};

// [rbf]: the network (its input and kernels size it: structural) and its adaptation law.
const Setting<RbfParams> kRbf[] = {
    {"rbf.law", "", false,
     [](IniReader& r, Key k, RbfParams& b) { b.law = r.choice_or(k, {"stable", "paper_printed"}, "stable") == "stable" ? RbfLaw::Stable : RbfLaw::PaperPrinted; }},
    {"rbf.input", "", true, [](IniReader& r, Key k, RbfParams& b) {
       b.input = r.choice_or(k, {"command", "command_rate"}, "command") == "command" ? RbfInput::Command : RbfInput::CommandRate;
       // The kernel count is centres^dims (+1): on the two-dimensional input the default is 5
       // centres (26 kernels), the most that fit.
       if (b.input == RbfInput::CommandRate) b.centres = 5;
     }},
    // Bounding centres first keeps centres^dims small.
    {"rbf.centres", "1", true, [](IniReader& r, Key k, RbfParams& b) { b.centres = static_cast<int>(r.integer_or(k, 1, kMaxRbfFeatures, b.centres)); }},
    {"rbf.centre_min", "1", false, [](IniReader& r, Key k, RbfParams& b) { b.centre_min = r.number_in_or(k, -1e3, 1e3, b.centre_min); }},
    {"rbf.centre_max", "1", false, [](IniReader& r, Key k, RbfParams& b) {
       b.centre_max = r.number_in_or(k, -1e3, 1e3, b.centre_max);
       if (!(b.centre_max >= b.centre_min)) r.fail(k, "must be >= centre_min");
     }},
    {"rbf.width", "1", false, [](IniReader& r, Key k, RbfParams& b) { b.width = r.positive_upto_or(k, 1e3, b.width); }},
    {"rbf.rate_scale", "rad/s", false, [](IniReader& r, Key k, RbfParams& b) { b.rate_scale_rad_s = r.positive_upto_or(k, 1e3, b.rate_scale_rad_s); }},
    {"rbf.constant_unit", "", true, [](IniReader& r, Key k, RbfParams& b) {
       b.constant_unit = r.boolean_or(k, b.constant_unit);
       if (b.features() <= kMaxRbfFeatures) return;
       RbfParams most = b;
       while (most.centres > 1 && most.features() > kMaxRbfFeatures) --most.centres;
       const std::string why = std::to_string(b.centres) + " centres make " + std::to_string(b.features()) + " kernels per surface (" +
                               (b.input == RbfInput::CommandRate ? "centres^2 on rbf.input = command_rate" : "one per centre") +
                               (b.constant_unit ? ", + 1 for rbf.constant_unit" : "") + "), above the " + std::to_string(kMaxRbfFeatures) +
                               " allowed: at most " + std::to_string(most.centres) + " centres here";
       r.fail(r.has("rbf.centres") ? "rbf.centres" : k, why);
     }},
    {"rbf.gamma", "1", false, [](IniReader& r, Key k, RbfParams& b) {
       b.gamma = vec3_or(r, k, b.gamma);
       if ((b.gamma.array() < 0).any() || (b.gamma.array() > 1e6).any()) r.fail(k, "adaptation gains must be in [0, 1e6]");
     }},
    {"rbf.modification", "", false, [](IniReader& r, Key k, RbfParams& b) {
       const std::string mod = r.choice_or(k, {"none", "sigma", "e"}, "sigma");
       b.modification = mod == "sigma" ? RbfModification::Sigma : mod == "e" ? RbfModification::E : RbfModification::None;
     }},
    {"rbf.sigma", "1", false, [](IniReader& r, Key k, RbfParams& b) { b.sigma = r.number_in_or(k, 0, 1e6, b.sigma); }},
    {"rbf.e_mod", "1", false, [](IniReader& r, Key k, RbfParams& b) { b.e_mod = r.number_in_or(k, 0, 1e6, b.e_mod); }},
    {"rbf.projection_bound", "rad", false, [](IniReader& r, Key k, RbfParams& b) { b.projection_bound = r.number_in_or(k, 0, 1e3, b.projection_bound); }},
};

}  // namespace

NdiSettings read_ndi_settings(io::IniReader& r) { return read_settings(r, kNdi); }
AirspeedHoldGains read_airspeed_hold(io::IniReader& r) { return read_settings(r, kAirspeed); }
RbfParams read_rbf(io::IniReader& r) { return read_settings(r, kRbf); }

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

namespace {
// [ndo]: the error system's eigenvalues per channel, how they are matched, the accepted error.
const Setting<observer::NdoDesignRequest> kNdo[] = {
    {"ndo.poles", "1/s", false, [](IniReader& r, Key k, observer::NdoDesignRequest& n) {
       if (!r.has(k)) return;
       const auto parts = io::split_list(r.string(k));
       if (parts.size() != 2) r.fail(k, "give two eigenvalues per channel, e.g. -4, -5 or -4+2j, -4-2j");
       n.poles_per_channel = {parse_complex(parts[0], r, k), parse_complex(parts[1], r, k)};
       for (const auto& p : n.poles_per_channel)
         if (std::abs(p) > 1e4) r.fail(k, "eigenvalues must be within 1e4 of the origin");
     }},
    {"ndo.match", "", false, [](IniReader& r, Key k, observer::NdoDesignRequest& n) {
       n.match = r.choice_or(k, {"polynomial", "sorted"}, "polynomial") == "polynomial" ? observer::EigenMatch::Polynomial : observer::EigenMatch::Sorted;
     }},
    {"ndo.tolerance", "1", false, [](IniReader& r, Key k, observer::NdoDesignRequest& n) { n.tolerance = r.positive_upto_or(k, 1.0, n.tolerance); }},
};
}  // namespace

observer::NdoDesignRequest read_ndo_request(io::IniReader& r) { return read_settings(r, kNdo); }

std::vector<SettingKey> ndi_setting_keys() { return setting_keys(kNdi); }
std::vector<SettingKey> airspeed_setting_keys() { return setting_keys(kAirspeed); }
std::vector<SettingKey> rbf_setting_keys() { return setting_keys(kRbf); }
std::vector<SettingKey> ndo_setting_keys() { return setting_keys(kNdo); }

void declare_settings(ControllerInfo& info, std::initializer_list<std::vector<SettingKey>> sections) {
  for (const auto& sec : sections)
    for (const auto& k : sec) {
      info.key_units.emplace_back(k.key, k.units);
      if (k.structural) info.structural_keys.push_back(k.key);
    }
}

}  // namespace ftcmc::control
