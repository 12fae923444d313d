// The training flags of a cascade, bound straight onto CascadeOptions (regression/cascade.h) and
// ScaledViewOptions (regression/training_views.h): `gombf train` offers them all, `gombf demo` the sizes
// (--stages, --ferns, --features) and `gombf bench stage` a stage's (--depth, --shrinkage), each with the
// same range and help everywhere. A flag that is one field
// writes that field at parse time, so an unset flag keeps whatever the options held (CascadeOptions' own
// defaults for train, the demo's preset for demo). The flags that are not one field each are read into
// CascadeFlags / ScaledViewFlags and applied, in one place, by their Apply.
#pragma once

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <string>
#include <string_view>

#include "gombf/regression/cascade.h"
#include "gombf/regression/training_views.h"

namespace gombf::cli {

struct CascadeFlags {
  std::string regressor = "gombf";  // --regressor: gombf or esr
  // --ferns: per modality for gombf, in total for esr; -1 keeps the options' value (StageOptions'
  // defaults: 80 per modality, 320 for ESR).
  int ferns = -1;
  // --lambda: one relative ridge λ, or a list of candidates each stage chooses from on validation data;
  // empty: the options' λ.
  std::string lambda;
  // --starts E,R,T: the random expression, rotation and translation starts per image; empty: the options'.
  std::string starts;
  // --leaf-precision: float32, int16 or int8; empty: the options' (int16).
  std::string leaf_precision;

  // Writes the flags into `options` (kind, ferns, λ or its candidates, the start counts, the leaf precision). Fails
  // starting with `command` (e.g. "train") and naming the flag for a malformed value. A λ list is refused for ESR; that
  // it needs validation data is the command's to check.
  void Apply(CascadeOptions& options, std::string_view command) const;
};

// --depth and --shrinkage, onto a stage's options (also `gombf bench stage`'s).
void AddStageOptions(CLI::App* command, StageOptions& options);

// --stages, --ferns (into flags.ferns) and --features; with `with_regressor` --ferns's help names both
// regressors (the command has --regressor), else it is the GoMBF's ferns per modality.
void AddCascadeSizeOptions(CLI::App* command, CascadeOptions& options, CascadeFlags& flags, bool with_regressor);

// Everything `gombf train` sets of a cascade: --regressor, the sizes above, the stage options above, --lambda,
// --starts, --rotation-sigma, --translation-sigma, --depth-sigma, --expression-start-pose, --feature-radius
// and --seed (also the scaled views' seed: give it to ScaledViewFlags::Apply). Not --threads: the command
// decides what else its threads run.
void AddCascadeOptions(CLI::App* command, CascadeOptions& options, CascadeFlags& flags);

struct ScaledViewFlags {
  std::string train_eye_px = fmt::format("{:g},{:g}", ScaledViewOptions{}.min_eye_px, ScaledViewOptions{}.max_eye_px);
  bool none = false;  // --no-scaled-views

  // Writes --train-eye-px into `views` and the seed of the run. Fails naming the flag.
  void Apply(ScaledViewOptions& views, uint64_t seed, std::string_view command) const;
};

// --scale-copies (onto views.copies), --train-eye-px MIN,MAX and --no-scaled-views.
void AddScaledViewOptions(CLI::App* command, ScaledViewOptions& views, ScaledViewFlags& flags);
// --photometric-share, -contrast, -blur, -noise, -jpeg onto PhotometricViewOptions (its seed is the caller's).
void AddPhotometricViewOptions(CLI::App* command, PhotometricViewOptions& options);

}  // namespace gombf::cli
