#include "runner/progress.h"

#include <cmath>
#include <cstdio>

namespace occloop {

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = static_cast<long>(std::lround(seconds));
  char buf[32];
  if (s >= 3600) {
    std::snprintf(buf, sizeof(buf), "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  } else {
    std::snprintf(buf, sizeof(buf), "%ld:%02ld", s / 60, s % 60);
  }
  return buf;
}

double EstimateRemaining_s(const ProgressState& state) {
  if (state.done == 0) return -1.0;
  if (state.done >= state.total) return 0.0;
  return state.elapsed_s / static_cast<double>(state.done) * static_cast<double>(state.total - state.done);
}

std::string ProgressBar(const ProgressState& state, int bar_width) {
  const double fraction = state.total == 0 ? 1.0 : static_cast<double>(state.done) / static_cast<double>(state.total);
  const int filled = static_cast<int>(fraction * bar_width);
  std::string bar = "[";
  for (int i = 0; i < bar_width; ++i) bar += i < filled ? '#' : '.';
  bar += "] ";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%zu/%zu runs, %zu failed, %s elapsed, ETA %s", state.done, state.total,
                state.failed, FormatDuration(state.elapsed_s).c_str(),
                FormatDuration(EstimateRemaining_s(state)).c_str());
  bar += buf;
  if (state.skipped > 0) bar += ", " + std::to_string(state.skipped) + " resumed";
  return bar;
}

std::string ProgressLine(const ProgressState& state, const std::string& run_id, bool ok, const std::string& error,
                         double run_wall_s) {
  char head[64];
  std::snprintf(head, sizeof(head), "[%zu/%zu] ", state.done, state.total);
  char tail[64];
  std::snprintf(tail, sizeof(tail), " (%.1f s)", run_wall_s);
  std::string line = head + run_id + (ok ? " ok" : " failed") + tail;
  if (!ok && !error.empty()) line += ": " + error;
  return line;
}

}  // namespace occloop
