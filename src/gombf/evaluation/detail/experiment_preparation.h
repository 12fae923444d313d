// What every experiment of experiments.h shares before it trains its own models: the sizes (tiny |
// quick | default, with the command's overrides), the face model, the two stage caches (the shared
// cache folder and OUT), the labels, the test videos (afw pseudo-videos, synthetic ground-truth videos),
// the synthetic training sets, and training a cascade into OUT/models/. Used by the experiment_*.cc files.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "gombf/evaluation/experiments.h"
#include "gombf/evaluation/pipeline_steps.h"
#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/regression/cascade.h"
#include "gombf/synthesis/image_synthesis.h"

namespace gombf::detail {

// The numbers an experiment size stands for.
struct ExperimentSizes {
  std::string name;
  int train_images = 0, validation_images = 0;
  int stages = 0, ferns_per_modality = 0, depth = 0, features = 0;
  int expression_starts = 0, rotation_starts = 0, translation_starts = 0;
  int pseudo_videos = 0, pseudo_frames = 0;
  int synth_videos = 0, synth_frames = 0, video_width = 640, video_height = 480;
  int syn_images = 0, syn_size = 300, supersampling = 2;
  int tracker_starts = 20;
  bool label_all = false;  // label the whole face folders (else only what the size uses)
};

// The size's numbers with the options' overrides (train_images, stages, ferns_per_modality, features).
ExperimentSizes SizesFor(ExperimentSize size, const ExperimentOptions& overrides);

// What every experiment shares: the model, the sizes, the shared data and the test videos.
struct ExperimentContext {
  ExperimentOptions options;
  ExperimentSizes sizes;
  FaceModel model;
  LandmarkBasis basis;
  StepCache shared;  // the cache folder
  StepCache local;   // OUT
  std::filesystem::path real_labels, validation_labels;
  std::vector<std::filesystem::path> test_videos;  // afw pseudo-videos, then synthetic ones
  std::unique_ptr<TrackingResources> resources;

  ExperimentContext(const ExperimentOptions& options, const std::filesystem::path& cache_dir);
};

// Labels (unless given), writes the test videos and loads the tracking resources, each a stage of the
// shared cache.
void PrepareSharedData(ExperimentContext& ctx);

// A synthetic training set of the size's image count (SynData1 = phong, 2 = ibl, 3 = transfer from the
// real labels), in the shared cache; returns its .gds.
std::filesystem::path SyntheticSet(ExperimentContext& ctx, SynthStyle style);

// The size's cascade for `kind`; GoMBF's K ferns per modality and ESR's 4K ferns in total.
CascadeOptions BaseCascade(const ExperimentContext& ctx, RegressorKind kind);

// Trains OUT/models/NAME.gmbf on `sets` (the first `max_images` images, 0: all), validated on the afw labels.
TrainingRun TrainModel(ExperimentContext& ctx, const std::string& name, const std::vector<std::filesystem::path>& sets,
                       const CascadeOptions& options, int max_images);

// The experiments, one file each (experiment_<name>.cc). Each writes its models, tracks and plots into
// OUT and returns the text of OUT/report.md (RunExperiment adds the run time and writes it).
std::string RunGombfVsEsr(ExperimentContext& ctx);
std::string RunTrainingData(ExperimentContext& ctx);
std::string RunAblations(ExperimentContext& ctx);

}  // namespace gombf::detail
