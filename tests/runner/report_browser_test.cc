// The report and a scenario page in a real browser (Debian's headless
// Chromium): screenshots are taken and are not blank, the plots have a drawn
// size and drawn lines, and the scenario page's <video> loads with a non-zero
// duration (an H.264 file; browsers refuse the MPEG-4 Part 2 files occloop
// wrote before). ctest label "browser": without Chromium the test is skipped
// with a message (scripts/install-deps.sh installs it).
// Screenshots: <build>/report_browser_test/shots/{report,scenario}.png.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>
#include <regex>

#include "core/io.h"
#include "tests/test_util.h"

namespace occloop {
namespace {

namespace fs = std::filesystem;

std::string BaseDir() { return testing::BinaryDir() + "/report_browser_test"; }

std::string Chromium() {
  if (const char* env = std::getenv("OCCLOOP_CHROMIUM")) return env;
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (fs::exists(p)) return p;
  }
  return "";
}

int RunBinary(const std::string& binary, const std::vector<std::string>& args, std::string* output) {
  static int counter = 0;
  const std::string log = BaseDir() + "/cmd-" + std::to_string(counter++) + ".log";
  const int code = testing::WaitProcess(testing::StartProcess(binary, args, log));
  *output = ReadFileToString(log);
  return code;
}

std::vector<std::string> Headless(const std::string& profile) {
  return {"--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--allow-file-access-from-files",
          "--user-data-dir=" + profile};
}

// A screenshot that shows something: mostly not one colour.
void ExpectDrawn(const std::string& png, int width, int height) {
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << png;
  EXPECT_EQ(img.cols, width);
  EXPECT_EQ(img.rows, height);
  cv::Mat gray;
  cv::cvtColor(img, gray, cv::COLOR_BGR2GRAY);
  const int non_white = cv::countNonZero(gray < 245);
  EXPECT_GT(non_white, width * height / 50) << png << ": only " << non_white << " non-white pixels";
}

TEST(ReportBrowser, ReportAndScenarioPageRenderAndTheVideoPlays) {
  const std::string chromium = Chromium();
  if (chromium.empty()) GTEST_SKIP() << "Chromium not found (scripts/install-deps.sh installs Debian's chromium; or ctest -LE browser)";
  fs::remove_all(BaseDir());
  fs::create_directories(BaseDir() + "/shots");
  const std::string out = BaseDir() + "/run";
  std::string log;
  ASSERT_EQ(RunBinary(OCCLOOP_BIN, {"run", testing::SourceDir() + "/scenarios/suites/smoke.yaml", "--planner", "idm+gate",
                              "--video", "-j", "2", "--out", out, "--cache", BaseDir() + "/.cache"},
                &log),
            0)
      << log;
  const std::string page_dir = out + "/scenarios/smoke_blocked_lane-s0";
  ASSERT_TRUE(FileExists(page_dir + "/video.mp4"));
  const std::string profile = BaseDir() + "/profile";
  // Screenshots of both pages.
  for (const auto& [name, url, h] : std::vector<std::tuple<std::string, std::string, int>>{
           {"report", out + "/report.html", 2400}, {"scenario", page_dir + "/index.html", 2600}}) {
    std::vector<std::string> args = Headless(profile);
    const std::string png = BaseDir() + "/shots/" + name + ".png";
    args.push_back("--window-size=1280," + std::to_string(h));
    args.push_back("--screenshot=" + png);
    args.push_back("file://" + url);
    ASSERT_EQ(RunBinary(chromium, args, &log), 0) << log;
    ExpectDrawn(png, 1280, h);
    std::printf("screenshot: %s\n", png.c_str());
  }
  // A probe page beside the scenario page: loads it in a frame and the video
  // on its own, and writes what the browser measured into the DOM.
  const std::string probe = page_dir + "/probe.html";
  WriteFileAtomic(probe, R"(<!DOCTYPE html><html><body>
<iframe id="f" src="index.html" width="1000" height="800"></iframe>
<video id="v" preload="metadata" muted src="video.mp4"></video>
<div id="plots">pending</div><div id="video">pending</div>
<script>
const v = document.getElementById('v');
v.addEventListener('loadedmetadata', () => { document.getElementById('video').textContent = 'duration=' + v.duration; });
v.addEventListener('error', () => { document.getElementById('video').textContent = 'error=' + (v.error ? v.error.code : '?'); });
document.getElementById('f').addEventListener('load', () => {
  const doc = document.getElementById('f').contentDocument;
  const plots = doc.querySelectorAll('svg.plot');
  let sized = 0, lines = 0;
  plots.forEach(p => { const r = p.getBoundingClientRect(); if (r.width > 100 && r.height > 50) sized++; });
  doc.querySelectorAll('svg.plot polyline').forEach(l => { if (l.getTotalLength() > 10) lines++; });
  document.getElementById('plots').textContent = 'plots=' + plots.length + ' sized=' + sized + ' lines=' + lines;
});
</script></body></html>)");
  std::vector<std::string> args = Headless(profile);
  args.insert(args.end(), {"--virtual-time-budget=15000", "--dump-dom", "file://" + probe});
  ASSERT_EQ(RunBinary(chromium, args, &log), 0) << log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("plots=(\\d+) sized=(\\d+) lines=(\\d+)"))) << log;
  EXPECT_EQ(std::stoi(m[1]), 6) << "BEV, four series over time, the gate strip";
  EXPECT_EQ(std::stoi(m[2]), 6) << "every plot has a drawn size";
  EXPECT_GE(std::stoi(m[3]), 5) << "route, paths and series drawn as lines";
  ASSERT_TRUE(std::regex_search(log, m, std::regex("duration=([0-9.]+)"))) << "the video did not load: " << log;
  EXPECT_GT(std::stod(m[1]), 5.0);
}

}  // namespace
}  // namespace occloop
