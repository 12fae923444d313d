// PNG line and bar charts through gnuplot (Debian gnuplot-nox), for every layer that reports numbers
// as a picture: training convergence (regression), CED curves and per-video errors (evaluation).
// The data go into the gnuplot script itself (datablocks), so one script file fully describes a plot.
// Uses the pngcairo terminal where this gnuplot has it, else png. Fails naming gnuplot when it is not
// installed, and with gnuplot's own message when it rejects the script.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace gombf {

struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;  // non-finite values are drawn as gaps
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  std::optional<std::pair<double, double>> x_range, y_range;
  bool markers = false;  // a point marker at every sample as well as the line
  bool log_y = false;
  bool integer_x_ticks = false;      // e.g. cascade stages
  std::string legend = "top right";  // a gnuplot key position, or "off"
  int width_px = 900, height_px = 600;
};

struct BarSeries {
  std::string name;
  std::vector<double> values;  // one per category; non-finite values leave the bar out
};

struct BarPlot {
  std::string title, y_label;
  std::vector<std::string> categories;  // x tick labels (one group of bars each)
  std::vector<BarSeries> series;        // one bar per category per series, side by side
  std::optional<std::pair<double, double>> y_range;
  std::optional<double> reference_y;  // a dashed horizontal line (e.g. the 0.08 failure threshold)
  std::string reference_label;
  int width_px = 1200, height_px = 500;
};

void WriteLinePlot(const std::filesystem::path& png, const LinePlot& plot);
void WriteBarPlot(const std::filesystem::path& png, const BarPlot& plot);

// The gnuplot executable found on PATH; fails naming gnuplot and its Debian package when absent.
std::filesystem::path FindGnuplot();
// Runs gnuplot on a script; fails with gnuplot's error output naming `what_for`.
void RunGnuplot(const std::string& script, const std::string& what_for);

}  // namespace gombf
