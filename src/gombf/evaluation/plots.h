// The evaluation's standard pictures, on io/plot.h (gnuplot): CED curves of several methods, per-video
// bars (the paper's Figs. 4, 12, 13) and per-stage convergence curves.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "gombf/evaluation/metrics.h"
#include "gombf/io/plot.h"

namespace gombf {

struct MethodErrors {
  std::string name;
  std::vector<double> errors;  // one per frame, +inf for missing predictions
};

// CED of each method from 0 to max_error; the legend carries each method's AUC and failure share.
void PlotCed(const std::filesystem::path& png, const std::vector<MethodErrors>& methods, const std::string& title,
             double max_error = kFailureThreshold);

// One group of bars per video, one bar per method (values[method][video]); the failure threshold as a
// dashed line when `threshold_line`.
void PlotPerVideo(const std::filesystem::path& png, const std::vector<std::string>& videos,
                  const std::vector<std::string>& methods, const std::vector<std::vector<double>>& values,
                  const std::string& title, const std::string& y_label, bool threshold_line = true);

// y per cascade stage (x = 0 … T) for several series, e.g. the training error of each start shape.
void PlotConvergence(const std::filesystem::path& png, const std::vector<PlotSeries>& series, const std::string& title,
                     const std::string& y_label = "mean normalised error");

}  // namespace gombf
