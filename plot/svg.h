// Inline SVG plots for the HTML pages runner/ writes (report.html, the
// scenario pages, comparisons): no scripts, no network (the pages open
// offline), and the same data give the same bytes.
//
// Written here rather than taken from a charting library: Debian packages no
// C++ library that emits SVG, and a JavaScript one from npm would put a
// bundle and a script runtime into every page for four plot kinds. What is
// here: line/step plots over a shared x axis with event markers, equal-aspect
// bird's-eye plots of polylines, interval plots (one row per category: the
// values as dots, the mean and its confidence interval as a bar) and event
// strips (one row per kind of event, a mark at each time).
//
// Conventions: NaN (or an absent value) breaks a line and draws no point;
// axes get "nice" ticks (1, 2, 5 x 10^k); every <svg> carries
// class="plot" and data-series="<number of drawn series>" so tests and
// readers can find what was drawn; colours are CSS colour strings.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace occloop::plot {

/// One line of a line plot (or of a BEV plot, in metres).
struct Series {
  explicit Series(std::string label_in = "", std::string color_in = "#1f77b4")
      : label(std::move(label_in)), color(std::move(color_in)) {}
  std::string label;
  std::vector<double> x, y;
  std::string color;
  bool step = false;     ///< hold each value until the next x (piecewise constant)
  bool dashed = false;
  bool points = false;   ///< draw a dot at each sample instead of a line
  double width_px = 1.5;
};

/// A vertical event marker on a line plot's x axis (or a point on a BEV plot).
struct Marker {
  double x = 0.0;
  double y = 0.0;        ///< BEV plots only; line plots draw a full-height line
  std::string color = "#d62728";
  std::string label;     ///< tooltip (<title>)
};

struct PlotFrame {
  std::string title;
  std::string x_label, y_label;
  int width_px = 720, height_px = 180;
  std::optional<double> x_min, x_max, y_min, y_max;  ///< fixed ranges (else from the data)
};

/// y over x for each series, with markers. Empty or all-NaN input draws the
/// axes and "no data".
std::string LinePlot(const PlotFrame& frame, const std::vector<Series>& series, const std::vector<Marker>& markers = {});

/// x, y in metres at equal scale (the frame's width; height follows the
/// data's aspect, clamped to [width/4, width]).
std::string BevPlot(const PlotFrame& frame, const std::vector<Series>& paths, const std::vector<Marker>& points = {});

/// One row per category: the per-item values as dots and the mean with its
/// interval as a bar. Values that are NaN are left out.
struct IntervalRow {
  IntervalRow() = default;
  IntervalRow(std::string label_in, std::vector<double> values_in, double mean_in, double low_in, double high_in)
      : label(std::move(label_in)), values(std::move(values_in)), mean(mean_in), low(low_in), high(high_in) {}
  std::string label;
  std::vector<double> values;
  double mean = 0.0, low = 0.0, high = 0.0;  ///< NaN: no bar
  std::string color = "#1f77b4";
};
std::string IntervalPlot(const PlotFrame& frame, const std::vector<IntervalRow>& rows,
                         std::optional<double> reference_x = std::nullopt);

/// One row per kind of event on a shared time axis; each Marker is a mark at
/// its x, coloured, with its label as tooltip.
struct EventRow {
  explicit EventRow(std::string label_in = "") : label(std::move(label_in)) {}
  std::string label;
  std::vector<Marker> events;
};
std::string EventStripPlot(const PlotFrame& frame, const std::vector<EventRow>& rows);

/// A legend row (coloured swatches with labels) as HTML.
std::string LegendHtml(const std::vector<Series>& series);

/// "Nice" ticks covering [lo, hi], about `target` of them.
std::vector<double> NiceTicks(double lo, double hi, int target);

/// Escapes &, <, >, " for HTML/SVG text and attributes.
std::string Escape(const std::string& text);

}  // namespace occloop::plot
