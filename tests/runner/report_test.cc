// What users look at, through the built `occloop` binary on the smoke suite:
//   - every run gets a scenario page with its plots, report.html has the
//     suite plots and links them, timeline.json has one entry per step;
//   - `occloop report RUN_DIR` rewrites the same bytes;
//   - `occloop report A B --out C` pairs runs and its paired mean equals a
//     difference computed here from the two summaries;
//   - `occloop check` writes that comparison on a regression;
//   - bad input: one line naming the file, exit 2.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include "core/io.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

const std::string kSmokeSuite = testing::SourceDir() + "/scenarios/suites/smoke.yaml";

std::string BaseDir() { return testing::BinaryDir() + "/report_test"; }

int RunOccloop(const std::vector<std::string>& args, std::string* output = nullptr) {
  static int counter = 0;
  const std::string log = BaseDir() + "/cmd-" + std::to_string(counter++) + ".log";
  const int code = testing::WaitProcess(testing::StartProcess(OCCLOOP_BIN, args, log));
  if (output != nullptr) *output = ReadFileToString(log);
  return code;
}

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

class ReportTest : public ::testing::Test {
 protected:
  static std::string Idm() { return BaseDir() + "/idm"; }
  static std::string Gated() { return BaseDir() + "/idm+gate"; }
  static std::string Expert() { return BaseDir() + "/expert"; }
  static void SetUpTestSuite() {
    fs::remove_all(BaseDir());
    fs::create_directories(BaseDir());
    const std::string cache = BaseDir() + "/.cache";
    std::string log;
    ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "idm", "-j", "2", "--out", Idm(), "--cache", cache}, &log), 0) << log;
    ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "idm+gate", "-j", "2", "--out", Gated(), "--cache", cache}, &log), 0)
        << log;
    ASSERT_EQ(RunOccloop({"run", kSmokeSuite, "--planner", "expert", "-j", "2", "--out", Expert(), "--cache", cache}, &log), 0)
        << log;
  }
};

TEST_F(ReportTest, EveryRunHasAPageWithPlotsAndTheReportLinksThem) {
  const nlohmann::json summary = ReadJsonFile(Gated() + "/summary.json");
  const std::string report = ReadFileToString(Gated() + "/report.html");
  int measured = 0;
  for (auto it = summary["metrics"].begin(); it != summary["metrics"].end(); ++it) measured += it.value()["n"].get<int>() > 0;
  EXPECT_EQ(Count(report, "<svg class=\"plot\""), measured) << "one suite plot per measured metric";
  ASSERT_EQ(summary["runs"].size(), 3u);
  for (const auto& run : summary["runs"]) {
    const std::string id = run["run_id"];
    const std::string dir = Gated() + "/scenarios/" + id;
    EXPECT_NE(report.find("<a href=\"scenarios/" + id + "/index.html\">"), std::string::npos) << id;
    const std::string page = ReadFileToString(dir + "/index.html");
    // The BEV (route, expert, planned, executed), four series over time, the gate strip.
    EXPECT_NE(page.find("data-series=\"4\""), std::string::npos) << id;
    EXPECT_EQ(Count(page, "<svg class=\"plot\""), 6) << id;
    EXPECT_NE(page.find("Decisions of the safety gate"), std::string::npos) << id;
    EXPECT_NE(page.find("Collisions and infractions"), std::string::npos) << id;
    // timeline.json: one entry per 0.1 s step, t = 0 included.
    const nlohmann::json tl = ReadJsonFile(dir + "/timeline.json");
    const nlohmann::json result = ReadJsonFile(dir + "/result.json");
    const double duration = result["metrics"]["duration_s"];
    EXPECT_EQ(tl["t_s"].size(), static_cast<size_t>(std::lround(duration / 0.1)) + 1) << id;
    EXPECT_EQ(tl["speed_mps"].size(), tl["t_s"].size());
    EXPECT_FALSE(tl["route_W"].empty());
    EXPECT_FALSE(tl["expert_W"].empty()) << "a planner run is compared with the expert";
  }
}

TEST_F(ReportTest, RewritingTheReportGivesTheSameBytes) {
  const std::string before = ReadFileToString(Gated() + "/report.html");
  const std::string page = Gated() + "/scenarios/smoke_blocked_lane-s0/index.html";
  const std::string page_before = ReadFileToString(page);
  fs::remove(page);
  std::string log;
  ASSERT_EQ(RunOccloop({"report", Gated()}, &log), 0) << log;
  EXPECT_EQ(ReadFileToString(Gated() + "/report.html"), before);
  EXPECT_EQ(ReadFileToString(page), page_before);
}

// Rounds like the page (%.3f).
std::string Fixed3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", v);
  return buf;
}

TEST_F(ReportTest, ComparisonPairsRunsByScenarioAndSeed) {
  const std::string out = BaseDir() + "/compare";
  std::string log;
  ASSERT_EQ(RunOccloop({"report", Idm(), Gated(), "--out", out}, &log), 0) << log;
  const std::string html = ReadFileToString(out + "/index.html");
  // The paired mean of route_completion, computed here from the two summaries.
  const nlohmann::json sa = ReadJsonFile(Idm() + "/summary.json"), sb = ReadJsonFile(Gated() + "/summary.json");
  std::map<std::string, double> a;
  for (const auto& r : sa["runs"]) a[r["run_id"]] = r["values"]["route_completion"];
  double sum = 0.0;
  int n = 0;
  for (const auto& r : sb["runs"]) {
    sum += r["values"]["route_completion"].get<double>() - a.at(r["run_id"]);
    ++n;
  }
  ASSERT_EQ(n, 3);
  const size_t row = html.find("<tr><td class=\"l\">route_completion</td>");
  ASSERT_NE(row, std::string::npos);
  const std::string line = html.substr(row, html.find("</tr>", row) - row);
  EXPECT_NE(line.find(">" + Fixed3(sum / n) + " ["), std::string::npos) << line;
  EXPECT_NE(line.find("(n 3)"), std::string::npos) << line;
  EXPECT_NE(html.find("A: idm (reference)"), std::string::npos);
  EXPECT_NE(html.find("<a href=\"../idm/report.html\">"), std::string::npos) << "links each batch's report";
  EXPECT_GT(Count(html, "<svg class=\"plot\""), 5) << "paired-difference plots per metric";
  EXPECT_EQ(html, (RunOccloop({"report", Idm(), Gated(), "--out", out}), ReadFileToString(out + "/index.html")));
}

TEST_F(ReportTest, CheckWritesTheComparisonOnARegression) {
  // idm against the expert as the baseline: it completes less of the route.
  const nlohmann::json expert = ReadJsonFile(Expert() + "/summary.json"), idm = ReadJsonFile(Idm() + "/summary.json");
  ASSERT_LT(idm["metrics"]["route_completion"]["mean"].get<double>(),
            expert["metrics"]["route_completion"]["mean"].get<double>() - 0.05);
  std::string log;
  ASSERT_EQ(RunOccloop({"check", "--baseline", Expert() + "/summary.json", "--candidate", Idm() + "/summary.json",
                        "--metric", "route_completion", "--tolerance", "0", "--report", BaseDir() + "/check"},
                       &log),
            1)
      << log;
  EXPECT_NE(log.find("comparison: " + BaseDir() + "/check/index.html"), std::string::npos) << log;
  const std::string html = ReadFileToString(BaseDir() + "/check/index.html");
  EXPECT_NE(html.find("A: expert (expert) (reference)"), std::string::npos) << "a bare summary.json is labelled by its folder";
  EXPECT_NE(html.find("<tr><td class=\"l\">route_completion</td>"), std::string::npos);
  // Not worse: no page.
  EXPECT_EQ(RunOccloop({"check", "--baseline", Idm() + "/summary.json", "--candidate", Idm() + "/summary.json",
                        "--report", BaseDir() + "/check_same"}, &log), 0)
      << log;
  EXPECT_FALSE(FileExists(BaseDir() + "/check_same/index.html"));
}

TEST_F(ReportTest, BadInputNamesTheFile) {
  const std::string not_a_run = BaseDir() + "/not_a_run";
  fs::create_directories(not_a_run);
  std::string log;
  EXPECT_EQ(RunOccloop({"report", not_a_run}, &log), 2);
  EXPECT_NE(log.find(not_a_run + "/run.yaml"), std::string::npos) << log;
  EXPECT_EQ(RunOccloop({"report", Idm(), Gated()}, &log), 2) << "several folders need --out";
  EXPECT_NE(log.find("--out"), std::string::npos) << log;
  // Another suite's folder: a copy whose run.yaml names another suite.
  const std::string other = BaseDir() + "/other_suite";
  fs::copy(Idm(), other, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  std::string yaml = ReadFileToString(other + "/run.yaml");
  yaml.replace(yaml.find("name: smoke"), 11, "name: other");
  WriteFileAtomic(other + "/run.yaml", yaml);
  EXPECT_EQ(RunOccloop({"report", Idm(), other, "--out", BaseDir() + "/bad"}, &log), 2);
  EXPECT_NE(log.find(other + ": suite"), std::string::npos) << log;
  // A broken summary.json: the file and the position.
  WriteFileAtomic(other + "/summary.json", "{\"metrics\": [");
  EXPECT_EQ(RunOccloop({"report", other}, &log), 2);
  EXPECT_NE(log.find(other + "/summary.json"), std::string::npos) << log;
}

}  // namespace
}  // namespace occloop
