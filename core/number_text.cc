#include "core/number_text.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace occloop {

std::string ShortestDecimal(double value) {
  if (!std::isfinite(value)) throw std::invalid_argument("ShortestDecimal: not a finite number");
  std::string best;
  for (int precision = 1; precision <= 17; ++precision) {
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.*g", precision, value);
    if (std::strtod(buf, nullptr) != value) continue;
    if (best.empty() || std::strlen(buf) < best.size()) best = buf;
  }
  return best;
}

std::optional<double> ParseFiniteNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace occloop
