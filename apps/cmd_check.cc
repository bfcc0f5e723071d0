// `occloop check`: fails (exit 1) when a candidate suite summary drives worse
// than a baseline beyond tolerance and noise; exit 2 on bad input. The rule
// is documented in metrics/regression.h. On a regression it also writes the
// two side by side (runner/comparison.h) and prints where.
#include <filesystem>
#include <iostream>

#include "apps/command_registry.h"
#include "core/log.h"
#include "metrics/regression.h"
#include "runner/comparison.h"

namespace occloop::apps {
namespace {
const CommandRegistrar kRegistrar("check", [](CLI::App& app, int* exit_code) {
  CLI::App* cmd = app.add_subcommand(
      "check", "Compare a candidate summary.json with a baseline: exit 0 not worse, 1 regression, 2 bad input");
  auto options = std::make_shared<RegressionCheckOptions>();
  cmd->add_option("--baseline", options->baseline_path, "baseline summary.json")->required();
  cmd->add_option("--candidate", options->candidate_path, "candidate summary.json")->required();
  cmd->add_option("--tolerance", options->tolerance, "allowed worsening, absolute, in the metric's units")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--metric", options->metrics, "metric(s) to check (repeatable)")->capture_default_str();
  cmd->add_flag("--allow-failed-runs", options->allow_failed_runs,
                "do not fail when the candidate has more failed runs than the baseline");
  auto report_dir = std::make_shared<std::string>();
  cmd->add_option("--report", *report_dir,
                  "on a regression, write the baseline and candidate side by side to DIR/index.html "
                  "(default: check/ beside the candidate summary.json)");
  cmd->callback([options, report_dir, exit_code] {
    const RegressionCheckResult result = CheckRegression(*options);
    if (result.exit_code == 2) {
      std::cerr << FormatRegressionTable(*options, result);
    } else {
      std::cout << FormatRegressionTable(*options, result);
    }
    if (result.exit_code == 1) {
      const std::string dir = !report_dir->empty()
                                  ? *report_dir
                                  : (std::filesystem::path(options->candidate_path).parent_path() / "check").string();
      try {
        std::cout << "comparison: " << WriteComparison({options->baseline_path, options->candidate_path}, dir) << "\n";
      } catch (const std::exception& e) {
        Log().warn("no comparison page: {}", e.what());
      }
    }
    *exit_code = result.exit_code;
  });
  return cmd;
});
}  // namespace
}  // namespace occloop::apps
