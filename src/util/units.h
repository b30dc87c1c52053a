#pragma once
// Angle units from std::numbers::pi. The names say the direction: x_deg * kRadPerDeg is radians,
// x_rad * kDegPerRad is degrees.
#include <numbers>

namespace ftcmc::units {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2 * std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;

}  // namespace ftcmc::units
