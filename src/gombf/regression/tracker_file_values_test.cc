// Issue 13 class 5: the values inside a .gmbf, beyond its sizes and checksums: the training expressions
// (the L-nearest starts) must be weights in [0, 1], the training image count non-negative. Each message
// names the file, the section, the entry and the value.
#include <gtest/gtest.h>

#include <limits>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/regression/cascade_sizes.h"
#include "gombf/regression/cascade_trainer.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "error_message.h"

namespace gombf {
namespace {

const TrainedTracker& TinyTracker() {
  static const TrainedTracker tracker = [] {
    const FaceModel model = testing::ProceduralFaceModel();
    const testing::ProceduralSet train = testing::MakeProceduralSet(model, 12, 3, 64, 64, "values");
    CascadeTrainerOptions options;
    // The sizes as one table in two lines.
    // clang-format off
    options.cascade = CascadeWithSizes(
        {.stages = 1, .ferns_per_modality = 1, .ferns = 3, .depth = 2, .features = 12,
         .expression_starts = 2, .rotation_starts = 1, .translation_starts = 1});
    // clang-format on
    options.cascade.threads = 1;
    const LabelledImages images{&train.set, train.grey};
    return TrainCascade(model, images, nullptr, options);
  }();
  return tracker;
}

TEST(TrackerFileValues, TrainingExpressionsOutsideZeroToOneAreRefused) {
  for (const double bad : {1.5, -0.1, std::numeric_limits<double>::quiet_NaN()}) {
    TrainedTracker tracker = TinyTracker();
    tracker.training_expressions(2, 4) = bad;
    const std::string message =
        testing::ErrorMessageOf([&] { DecodeTrackerFile(EncodeTrackerFile(tracker), "t.gmbf"); });
    EXPECT_EQ(message, fmt::format("t.gmbf section TEXP: training expression 2 of image 4 = {} is not in [0, 1]", bad));
  }
  TrainedTracker tracker = TinyTracker();
  tracker.training.training_images = -3;
  EXPECT_EQ(testing::ErrorMessageOf([&] { DecodeTrackerFile(EncodeTrackerFile(tracker), "t.gmbf"); }),
            "t.gmbf section TRST: -3 training images");
  EXPECT_EQ(testing::ErrorMessageOf([&] { DecodeTrackerFile(EncodeTrackerFile(TinyTracker()), "t.gmbf"); }),
            "(no error)");
}

}  // namespace
}  // namespace gombf
