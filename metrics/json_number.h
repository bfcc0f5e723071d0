// Deterministic JSON numbers for metric outputs: rounded to a fixed quantum so
// that the printed bytes do not depend on the last bits of a float sum, and
// non-finite values written as null. Internal to metrics/ (and its users).
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>

namespace occloop::metrics_json {

constexpr double kQuantum = 1e-6;

/// Rounds to the nearest multiple of 1e-6 (half away from zero); -0 becomes 0.
inline double Round6(double x) {
  if (!std::isfinite(x)) return x;
  // round(x * 1e6) is an exact integer; dividing by 1e6 gives the double
  // nearest to that decimal, whose shortest representation is the decimal.
  double r = std::round(x * 1e6) / 1e6;
  if (r == 0.0) r = 0.0;
  return r;
}

/// A rounded number, or null when not finite.
inline nlohmann::json Num(double x) {
  if (!std::isfinite(x)) return nullptr;
  return Round6(x);
}

/// Reads a number written by Num (null -> NaN).
inline double NumOrNaN(const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  return std::nan("");
}

}  // namespace occloop::metrics_json
