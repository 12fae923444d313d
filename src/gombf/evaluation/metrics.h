// Landmark accuracy over frames (the paper's and 300VW's measures):
//   per-frame error  mean point-to-point distance over the 66 or 68 points / outer-eye-corner distance
//                    of the ground truth (core/landmarks.h NormalizedLandmarkError)
//   CED              cumulative error distribution: share of frames whose error is ≤ e
//   AUC@0.08         area under the CED from 0 to 0.08, divided by 0.08 (1 = every frame perfect)
//   failure share    share of frames with error > 0.08
// A frame without a prediction has error +inf: it counts in CED, AUC, failure share and median (as a
// failure) but not in the mean, which is over predicted frames only; `missing` says how many.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "gombf/core/landmarks.h"

namespace gombf {

inline constexpr double kFailureThreshold = 0.08;

struct FrameError {
  double error_66 = 0;
  double error_68 = 0;
};
// Fails when the ground truth's outer eye corners coincide (the error would be undefined).
FrameError ComputeFrameError(const Landmarks2D& prediction, const Landmarks2D& truth);
// Both errors +inf: a frame the method gave no landmarks for.
FrameError MissingFrameError();

struct ErrorStatistics {
  size_t frames = 0;         // every frame, missing ones included
  size_t missing = 0;        // frames with error +inf
  double mean = 0;           // over finite errors; NaN when there are none
  double median = 0;         // over all frames (+inf when half or more are missing); NaN when empty
  double auc = 0;            // area under the CED up to the threshold, in [0, 1]
  double failure_share = 0;  // error > threshold, missing included; NaN when empty
  double threshold = kFailureThreshold;
};

// Errors must not be NaN (+inf marks a missing prediction).
ErrorStatistics SummariseErrors(std::span<const double> errors, double threshold = kFailureThreshold);

// Exact area under the CED up to `threshold`, normalised: mean over frames of max(0, 1 − e/threshold).
double AreaUnderCed(std::span<const double> errors, double threshold = kFailureThreshold);

struct CedCurve {
  std::vector<double> error;     // thresholds, 0 … max_error
  std::vector<double> fraction;  // share of frames with error ≤ threshold
};
CedCurve CumulativeErrorDistribution(std::span<const double> errors, double max_error = kFailureThreshold,
                                     int steps = 161);

}  // namespace gombf
