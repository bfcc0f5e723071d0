// plot/svg.h: ticks, what is drawn, NaN gaps, clipping, escaping, bytes.
#include "plot/svg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <regex>

namespace occloop::plot {
namespace {

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(Svg, NiceTicksAreOneTwoFiveTimesAPowerOfTen) {
  EXPECT_EQ(NiceTicks(0.0, 10.0, 5), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  EXPECT_EQ(NiceTicks(0.0, 30.0, 8), (std::vector<double>{0, 5, 10, 15, 20, 25, 30}));
  const std::vector<double> small = NiceTicks(0.013, 0.087, 4);
  ASSERT_EQ(small.size(), 4u);
  EXPECT_NEAR(small[0], 0.02, 1e-12);
  EXPECT_NEAR(small[3], 0.08, 1e-12);
  EXPECT_TRUE(NiceTicks(1.0, 1.0, 4).empty());
  EXPECT_TRUE(NiceTicks(0.0, NAN, 4).empty());
}

TEST(Svg, LinePlotDrawsEachSeriesAndBreaksLinesAtNaN) {
  Series a("speed", "#123456");
  a.x = {0, 1, 2, 3, 4};
  a.y = {1, 2, NAN, 4, 5};  // two runs of finite samples: two polylines
  Series empty("nothing");
  empty.x = {0, 1};
  empty.y = {NAN, NAN};
  PlotFrame f;
  f.title = "Speed <m/s>";
  const std::string svg = LinePlot(f, {a, empty}, {{2.0, 0.0, "#f00", "collision & stop"}});
  EXPECT_NE(svg.find("data-series=\"1\""), std::string::npos) << "the all-NaN series is not drawn";
  EXPECT_EQ(Count(svg, "<polyline"), 2);
  EXPECT_NE(svg.find("stroke=\"#123456\""), std::string::npos);
  EXPECT_NE(svg.find("Speed &lt;m/s&gt;"), std::string::npos);
  EXPECT_NE(svg.find("collision &amp; stop"), std::string::npos);
  EXPECT_EQ(Count(svg, "class=\"marker\""), 1);
  // The data are clipped to the plot area (a nested viewport).
  EXPECT_NE(svg.find("overflow=\"hidden\""), std::string::npos);
  // Same input, same bytes.
  EXPECT_EQ(svg, LinePlot(f, {a, empty}, {{2.0, 0.0, "#f00", "collision & stop"}}));
  // Nothing to draw: the axes and "no data".
  EXPECT_NE(LinePlot(f, {empty}).find("no data"), std::string::npos);
}

TEST(Svg, StepSeriesHoldsEachValue) {
  Series s("gate");
  s.step = true;
  s.x = {0, 1};
  s.y = {0, 1};
  PlotFrame f;
  f.x_min = 0;
  f.x_max = 1;
  f.y_min = 0;
  f.y_max = 1;
  // Plot area: x 58..706 px, y 146 (y = 0) .. 24 (y = 1): the step goes right, then up.
  const std::string svg = LinePlot(f, {s});
  EXPECT_NE(svg.find("points=\"58.0,146.0 706.0,146.0 706.0,24.0\""), std::string::npos) << svg;
}

TEST(Svg, BevPlotKeepsOneScaleForBothAxes) {
  Series path("path");
  path.x = {0, 100};
  path.y = {0, 50};
  PlotFrame f;
  f.width_px = 472;  // 400 px of plot area
  f.x_min = 0;
  f.x_max = 100;
  f.y_min = 0;
  f.y_max = 50;
  const std::string svg = BevPlot(f, {path});
  // 4 px per metre in x, so 50 m of y are 200 px: the svg is 24 + 200 + 34 px high.
  EXPECT_NE(svg.find("height=\"258\""), std::string::npos) << svg.substr(0, 200);
  EXPECT_NE(svg.find("points=\"58.0,224.0 458.0,24.0\""), std::string::npos) << svg;
}

TEST(Svg, IntervalAndEventPlotsDrawARowPerCategory) {
  IntervalRow all("all runs", {0.1, 0.2, NAN, 0.6}, 0.3, 0.1, 0.5);
  IntervalRow type("merge", {0.4}, 0.4, NAN, NAN);
  const std::string iv = IntervalPlot(PlotFrame{}, {all, type}, 0.0);
  EXPECT_NE(iv.find("data-series=\"2\""), std::string::npos);
  EXPECT_EQ(Count(iv, "<circle"), 4) << "NaN values are left out";
  EXPECT_EQ(Count(iv, "stroke-dasharray=\"4,3\""), 1) << "the reference line";
  EventRow accepted("accepted");
  accepted.events = {{0.5, 0, "#0a0", "0.5 s"}, {1.0, 0, "#0a0", "1.0 s"}};
  EventRow stops("emergency stop");
  const std::string ev = EventStripPlot(PlotFrame{}, {accepted, stops});
  EXPECT_NE(ev.find("accepted (2)"), std::string::npos);
  EXPECT_NE(ev.find("emergency stop (0)"), std::string::npos);
  EXPECT_EQ(Count(ev, "class=\"marker\""), 2);
}

}  // namespace
}  // namespace occloop::plot
