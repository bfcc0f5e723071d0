// A candidate summary.json as `occloop check` reads it (CheckRegression
// against the committed smoke baseline, every metric the check knows), which
// never throws for bad input: exit code 2 with one line.
#include "metrics/regression.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  occloop::RegressionCheckOptions options;
  options.baseline_path = std::string(OCCLOOP_SOURCE_DIR) + "/tests/data/baselines/smoke/preworld-small/summary.json";
  options.candidate_path = occloop::fuzz::Scratch() + "/summary.json";
  options.metrics = {"collision_rate", "route_completion", "driving_score"};
  occloop::fuzz::WriteBytes(options.candidate_path, data, size);
  const occloop::RegressionCheckResult r = occloop::CheckRegression(options);
  occloop::FormatRegressionTable(options, r);
  return 0;
}
