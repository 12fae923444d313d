// The paper's experiments, one function each (`gombf experiment NAME`), each writing OUT/report.md with
// its tables and plots and a statement of what the paper found and whether this reproduction agrees:
//
//   gombf-vs-esr   (paper Figs. 4–5, training time) GoMBF (4 × K ferns) vs ESR (4K ferns) on the same real
//                  labels: per-stage training and validation error, training time per stage, tracking
//                  error on afw pseudo-videos and synthetic ground-truth videos, prediction time per frame.
//   training-data  (paper Figs. 12–13) RealData, SynData1 (phong), SynData2 (ibl), SynData3 (transfer
//                  from the real labels), their unions, alone and mixed with the real data: per-video bars
//                  and CED curves on the same videos.
//   ablations      L, T, K, M, λ, the global re-fit and the leaf quantisation, each varied around the
//                  default on the same train/test split.
//
// Shared data (labels, pseudo-videos, synthetic videos and sets) live in `cache` (default
// OUT/../cache) and are re-used by every experiment; every step is resumable (pipeline_steps.h).
// Test videos are initialized from their annotation (an oracle detector) so that the experiments
// compare regressors, not the face detector; the tracker's own failure detection stays on.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace gombf {

enum class ExperimentSize { kTiny, kQuick, kDefault };
ExperimentSize ParseExperimentSize(const std::string& name);  // "tiny" | "quick" | "default"

struct ExperimentOptions {
  std::string name;                         // gombf-vs-esr | training-data | ablations
  std::filesystem::path model;              // .gfm
  std::filesystem::path out;                // default out/experiments/NAME
  std::filesystem::path cache;              // default OUT/../cache
  std::filesystem::path faces_root;         // required: helen-train/ and afw/ (300-W style)
  std::filesystem::path real_labels;        // helen-train .gds; default: label faces_root/helen-train into the cache
  std::filesystem::path validation_labels;  // afw .gds; default: label faces_root/afw into the cache
  ExperimentSize size = ExperimentSize::kDefault;
  bool fresh = false;
  // As for the demo: an earlier run in `out` is continued; other contents are refused unless overwrite
  // (ExperimentOutputLayout's entries deleted first, every step run again; the shared cache is kept).
  bool overwrite = false;
  int threads = 0;
  // Overrides of the size's values (0: keep), e.g. the paper's K = 80 and M = 600.
  int train_images = 0, stages = 0, ferns_per_modality = 0, features = 0;
  void Validate() const;
};

// The names accepted by RunExperiment, in order.
const std::vector<std::string>& ExperimentNames();
// One line per experiment for --help.
std::string DescribeExperiments();

// Runs the experiment and returns OUT/report.md.
std::filesystem::path RunExperiment(const ExperimentOptions& options);

}  // namespace gombf
