// Building blocks of the demo and the experiments (demo_pipeline.h, experiments.h): resumable steps,
// training a tracker with its per-stage log, tracking a video folder with a chosen initializer, and
// scoring the result against ground truth. Everything calls the same library functions as the CLI
// commands (`gombf synth`, `gombf train`, `gombf track`, `gombf track-eval`, `gombf eval`).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gombf/core/output_paths.h"
#include "gombf/fitting/landmark_detector.h"
#include "gombf/fitting/landmark_fit.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/regression/cascade_trainer.h"
#include "gombf/regression/tracker_file.h"
#include "gombf/tracking/frame_result.h"
#include "gombf/tracking/track_evaluation.h"
#include "gombf/tracking/tracker.h"

namespace gombf {

// Resumable steps. A step is done when its stamp ROOT/.stages/<name>.stamp holds the same parameter
// text as now and every output it listed exists (and passes `valid`, when given). A step's outputs are
// written atomically by the library functions, and the stamp is written last, so an interrupted step
// simply runs again. `fresh` ignores every stamp (each step re-runs and overwrites its outputs). The
// stamp folder keeps its name `.stages/` so that earlier runs are still continued ("stage" otherwise
// means a cascade stage only).
class StepCache {
 public:
  StepCache(std::filesystem::path root, bool fresh);

  // Runs `work` unless the step is done; returns true when it ran. After an interrupt during `work`
  // (InterruptRequested()) the stamp is not written and gombf::Error("interrupted") is thrown, so the
  // pipeline stops with the finished steps kept.
  bool Run(const std::string& name, const std::string& parameters, const std::vector<std::filesystem::path>& outputs,
           const std::function<void()>& work, const std::function<bool()>& valid = {});
  bool IsDone(const std::string& name, const std::string& parameters,
              const std::vector<std::filesystem::path>& outputs) const;
  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path StampPath(const std::string& name) const;
  std::filesystem::path root_;
  bool fresh_;
};

// The output policy (core/output_paths.h) for a resumable pipeline's folder (the demo, the experiments):
// a folder holding .stages/ is an earlier run and is continued (finished steps are kept; a step that
// runs again first clears what it writes); any other non-empty folder is refused unless `overwrite`,
// which deletes what `layout` owns first (.stages/ included, so every step runs again). Returns true
// when an earlier run is continued.
bool PreparePipelineFolder(const std::filesystem::path& out, std::string_view option, bool overwrite,
                           const OutputFolderLayout& layout, const std::vector<std::filesystem::path>& inputs);

// Throws gombf::Error("interrupted") when Ctrl-C was pressed.
void ThrowIfInterrupted(const std::string& where);

// One training stage as logged by the trainer, kept next to the tracker (TRACKER.log.json) so a
// report can be written again without re-training.
struct TrainingRun {
  std::string name;
  TrainedTracker tracker;
  std::vector<StageLog> logs;  // stage 0 (the starts) first
  double seconds = 0;          // wall time of the whole training
  int training_images = 0;
};

struct TrainRequest {
  std::string name;                                  // for messages and reports
  std::vector<std::filesystem::path> training_sets;  // .gds files, concatenated
  std::filesystem::path validation_set;              // optional .gds: validation error per stage
  int max_images = 0;                                // use the first N images only (0: all)
  int max_validation_images = 0;
  CascadeOptions options;
  std::filesystem::path out;  // the .gmbf (checkpoint after every stage)
};

// Trains (resuming a checkpoint of the same request, skipping a finished tracker) and writes
// out + ".log.json" with the per-stage log. Prints one line per stage.
TrainingRun TrainTrackerStep(const FaceModel& model, const TrainRequest& request, StepCache& cache);
// Reads the tracker and its log back.
TrainingRun ReadTrainingRun(const std::filesystem::path& tracker_file, const FaceModel& model, const std::string& name);
// A text that changes whenever the request would train a different tracker (for stamps).
std::string DescribeTrainRequest(const TrainRequest& request);
// A copy of the tracker with only its first `stages` stages (the T ablation: no re-training).
TrainedTracker TruncatedTracker(const TrainedTracker& tracker, int stages);

// Where the tracker's first frame (and re-initializations) come from.
enum class InitializerKind {
  kDetector,             // Haar + dlib + the Eq. 10 fit, as `gombf track` does
  kAnnotation,           // the fit to the frame's annotated landmarks (annot/NNNNNN.pts): an oracle detector,
                         // so that experiments measure the regressor, not the face detector
  kDetectorOrAnnotation  // the detector, and the annotation where the detector finds no face
};
std::string_view InitializerKindName(InitializerKind kind);

// What tracking needs, loaded once (the fitter and dlib's predictor are shared by every video).
struct TrackingResources {
  const FaceModel& model;
  const LandmarkBasis& basis;
  std::unique_ptr<LandmarkFitter> fitter;
  std::unique_ptr<LandmarkDetector> detector;  // null until a detector initializer is needed
  TrackingResources(const FaceModel& model, const LandmarkBasis& basis);
  const LandmarkDetector& Detector();
};

struct TrackVideoRequest {
  std::filesystem::path input;  // a video file, an image folder or a 300VW video folder
  std::filesystem::path out;    // tracking.csv, landmarks/, identity.json, summary.json (+ overlay.mp4)
  InitializerKind initializer = InitializerKind::kDetector;
  TrackerOptions tracker;
  bool overlay_video = false;
  int64_t max_frames = -1;
  bool quiet = true;
};

struct TrackVideoResult {
  TrackingSummary summary;
  int detector_initializations = 0;    // initializations whose face came from the detector
  int annotation_initializations = 0;  // … from the annotation
};

// Tracks one video with the trained tracker. Annotation initializers read LandmarkFolder(input).
TrackVideoResult TrackVideoStep(TrackingResources& resources, const TrainedTracker& trained,
                                const TrackVideoRequest& request);

// Landmark errors (66 points, +inf for untracked frames) of a `gombf track` folder (its landmarks/)
// against a 300VW video folder's annot/, one per ground-truth frame.
std::vector<double> LandmarkErrorsAgainstAnnotation(const std::filesystem::path& video,
                                                    const std::filesystem::path& track_dir);

}  // namespace gombf
