// `occloop merge DIR... --out DIR`: joins the results of shards
// (`occloop run --shard i/N`) into one run folder and summary.
#include <iostream>

#include "apps/command_registry.h"
#include "core/log.h"
#include "runner/batch.h"
#include "runner/summary.h"

namespace occloop::apps {
namespace {
const CommandRegistrar kRegistrar("merge", [](CLI::App& app, int* exit_code) {
  auto sources = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("merge", "Join shard results into one summary");
  cmd->add_option("dirs", *sources, "Run folders of the shards")->required();
  cmd->add_option("--out", *out, "Output folder")->required();
  cmd->callback([&app, sources, out, exit_code] {
    SetLogLevel(app.get_option("--log-level")->as<std::string>());
    const MergeReport report = MergeRuns(*sources, *out);
    std::cout << SummaryTable(report.summary);
    std::cout << "merged " << report.runs << " runs from " << sources->size() << " folders into " << *out
              << "/summary.json\n";
    if (!report.missing.empty()) {
      std::cerr << "occloop merge: " << report.missing.size() << " suite entries have no result (indices";
      for (int i : report.missing) std::cerr << " " << i;
      std::cerr << ")\n";
    }
    *exit_code = (report.failed > 0 || !report.missing.empty()) ? 1 : 0;
  });
  return cmd;
});
}  // namespace
}  // namespace occloop::apps
