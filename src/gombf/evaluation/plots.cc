#include "gombf/evaluation/plots.h"

#include <fmt/format.h>

#include "gombf/core/error.h"

namespace gombf {

void PlotCed(const std::filesystem::path& png, const std::vector<MethodErrors>& methods, const std::string& title,
             double max_error) {
  GOMBF_CHECK(!methods.empty(), "{}: CED plot needs at least one method", png.string());
  LinePlot plot;
  plot.title = title;
  plot.x_label = "normalised point-to-point error";
  plot.y_label = "fraction of frames";
  plot.x_range = {{0.0, max_error}};
  plot.y_range = {{0.0, 1.02}};  // a curve at 1 stays visible above the frame
  plot.legend = "bottom right";
  for (const MethodErrors& method : methods) {
    const CedCurve curve = CumulativeErrorDistribution(method.errors, max_error, 321);
    const ErrorStatistics stats = SummariseErrors(method.errors, max_error);
    plot.series.push_back(
        {fmt::format("{} (AUC {:.3f}, failures {:.1f}%)", method.name, stats.auc, 100.0 * stats.failure_share),
         curve.error, curve.fraction});
  }
  WriteLinePlot(png, plot);
}

void PlotPerVideo(const std::filesystem::path& png, const std::vector<std::string>& videos,
                  const std::vector<std::string>& methods, const std::vector<std::vector<double>>& values,
                  const std::string& title, const std::string& y_label, bool threshold_line) {
  GOMBF_CHECK(methods.size() == values.size(), "{}: {} method names for {} value rows", png.string(), methods.size(),
              values.size());
  BarPlot plot;
  plot.title = title;
  plot.y_label = y_label;
  plot.categories = videos;
  for (size_t m = 0; m < methods.size(); ++m) plot.series.push_back({methods[m], values[m]});
  if (threshold_line) {
    plot.reference_y = kFailureThreshold;
    plot.reference_label = fmt::format("failure threshold {}", kFailureThreshold);
  }
  // Wide enough that many videos stay legible.
  plot.width_px = std::max(900, static_cast<int>(videos.size() * (20 + 14 * methods.size())) + 200);
  WriteBarPlot(png, plot);
}

void PlotConvergence(const std::filesystem::path& png, const std::vector<PlotSeries>& series, const std::string& title,
                     const std::string& y_label) {
  LinePlot plot;
  plot.title = title;
  plot.x_label = "cascade stage";
  plot.y_label = y_label;
  plot.series = series;
  plot.markers = true;
  plot.integer_x_ticks = true;
  plot.legend = "top right";
  WriteLinePlot(png, plot);
}

}  // namespace gombf
