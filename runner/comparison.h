// Several batches of one suite side by side (`occloop report RUN_DIR... --out
// DIR`, and `occloop check` on failure): DIR/index.html, static, no scripts.
//
// Each batch is a run folder of `occloop run` (run.yaml, summary.json), or a
// summary.json on its own (a committed baseline). The first is the reference. For every suite metric: each batch's mean and 95 %
// CI (from its summary.json), and for each later batch the paired
// difference to the first: the runs are paired by run_id (scenario and seed;
// only runs ok in both count), the difference's mean and a 95 % bootstrap CI
// over the pairs (metrics/aggregate.h BootstrapMean, fixed seed: the same
// folders give the same bytes). Overall and per scenario type, as tables and
// as interval plots of the paired differences around 0 (plot/svg.h).
// Pooled ratios (gate_rejection_rate, ...) are compared run by run on their
// per-run values, so their paired mean is a mean of per-run ratios.
#pragma once

#include <string>
#include <vector>

namespace occloop {

/// `batches`: run folders or summary.json files.
/// @throws InputError naming run.yaml or summary.json when a folder is not a
/// run folder, or when the batches ran different suites.
std::string ComparisonHtml(const std::vector<std::string>& run_dirs, const std::string& out_dir);

/// Writes <out_dir>/index.html (creating out_dir). Returns its path.
std::string WriteComparison(const std::vector<std::string>& run_dirs, const std::string& out_dir);

}  // namespace occloop
