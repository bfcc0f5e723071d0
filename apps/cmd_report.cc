// `occloop report RUN_DIR`: (re)writes a run folder's report.html and its
// scenario pages from the files on disk. `occloop report RUN_DIR... --out DIR`:
// puts several batches of one suite side by side (runner/comparison.h) in
// DIR/index.html, the first as the reference.
#include <filesystem>
#include <iostream>

#include "apps/command_registry.h"
#include "core/error.h"
#include "core/io.h"
#include "core/log.h"
#include "runner/comparison.h"
#include "runner/report.h"
#include "runner/results.h"

namespace occloop::apps {
namespace {

namespace fs = std::filesystem;

int RewriteReport(const std::string& dir) {
  const std::optional<RunConfig> config = ReadRunConfig(dir);
  if (!config) throw InputError((fs::path(dir) / "run.yaml").string(), "", "missing: not a run folder of `occloop run`");
  const std::string summary_path = (fs::path(dir) / "summary.json").string();
  if (!FileExists(summary_path)) throw InputError(summary_path, "", "missing: the batch has not finished");
  const nlohmann::json summary = ReadJsonFile(summary_path);
  std::vector<EpisodeResult> results;
  for (const RunConfig::Run& run : config->runs) {
    std::optional<EpisodeResult> r = ReadResult(RunDir(dir, run.run_id));
    if (r) results.push_back(std::move(*r));
  }
  WriteReportHtml(dir, *config, summary, results);
  std::cout << "wrote " << (fs::path(dir) / "report.html").string() << " and " << results.size() << " scenario pages\n";
  return 0;
}

const CommandRegistrar kRegistrar("report", [](CLI::App& app, int* exit_code) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Rewrite a run folder's report.html and scenario pages, or compare several run folders (--out)");
  cmd->add_option("dirs", *dirs, "Run folders of `occloop run` on the same suite; the first is the reference")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "Write a comparison of the folders to DIR/index.html");
  cmd->callback([&app, dirs, out, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    if (out->empty()) {
      if (dirs->size() != 1) throw CLI::ValidationError("--out", "comparing several run folders needs --out DIR");
      *exit_code = RewriteReport(dirs->front());
      return;
    }
    std::cout << "wrote " << WriteComparison(*dirs, *out) << "\n";
    *exit_code = 0;
  });
  return cmd;
});

}  // namespace
}  // namespace occloop::apps
