// The project logger. Library code logs through Log() only, never std::cerr.
#pragma once

#include <spdlog/spdlog.h>

#include <memory>

namespace occloop {

/// The one "occloop" logger (stderr, colour on a terminal). Thread-safe.
spdlog::logger& Log();
/// Replaces the logger's sinks (tests install a sink that fails on warnings).
void SetLogSinks(std::vector<spdlog::sink_ptr> sinks);
/// "trace", "debug", "info", "warn", "error", "off".
/// @throws std::invalid_argument for another name.
void SetLogLevel(const std::string& level);

}  // namespace occloop
