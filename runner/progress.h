// Progress text of a batch: a bar for a terminal, plain lines otherwise.
// Pure formatting; the caller decides where it goes (apps/ prints to stderr).
#pragma once

#include <cstddef>
#include <string>

namespace occloop {

struct ProgressState {
  size_t total = 0;        ///< runs this batch executes (skipped ones excluded)
  size_t done = 0;         ///< finished (ok or failed)
  size_t failed = 0;
  size_t skipped = 0;      ///< already complete (--resume)
  double elapsed_s = 0.0;
};

/// "1:05" / "1:02:03"; "--:--" for a negative or non-finite value.
std::string FormatDuration(double seconds);
/// Estimated seconds left: elapsed / done * (total - done); -1 before the first run ends.
double EstimateRemaining_s(const ProgressState& state);
/// "[########............] 5/12 runs, 1 failed, 0:42 elapsed, ETA 1:10" with a bar of `bar_width` cells.
std::string ProgressBar(const ProgressState& state, int bar_width = 30);
/// One plain line for a finished run: "[5/12] cut_in-s1 ok (3.2 s)" or "... failed: <error>".
std::string ProgressLine(const ProgressState& state, const std::string& run_id, bool ok, const std::string& error,
                         double run_wall_s);

}  // namespace occloop
