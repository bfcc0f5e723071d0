// Numbers as text, one rule each: the shortest decimal that reads back to the
// same double (what occloop writes into YAML, model names and run.yaml), and
// reading a whole string as one finite number (what flags and spec options
// take).
#pragma once

#include <optional>
#include <string>

namespace occloop {

/// The shortest "%.Ng" text (N = 1..17) that strtod reads back to exactly
/// `value` ("10", not "1e+01"; "0.1"). Finite values only.
/// @throws std::invalid_argument for NaN or infinity.
std::string ShortestDecimal(double value);

/// `text` as a finite double when all of it is one number ("1.5", "-2",
/// "1e-3"); nullopt for "", "1x", "nan", "inf" and anything else.
std::optional<double> ParseFiniteNumber(const std::string& text);

}  // namespace occloop
