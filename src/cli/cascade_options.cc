#include "cli/cascade_options.h"

#include "cli/list_options.h"
#include "cli/option_ranges.h"
#include "gombf/core/error.h"

namespace gombf::cli {

void CascadeFlags::Apply(CascadeOptions& options, std::string_view command) const {
  const RegressorKind kind = ParseRegressorKind(regressor);
  options.stage.kind = kind;
  if (ferns > 0) (kind == RegressorKind::kGombf ? options.stage.ferns_per_modality : options.stage.ferns) = ferns;
  if (!lambda.empty()) {
    // One λ, or candidates the stages choose from on the validation set.
    const std::vector<double> lambda_values = ParsePositiveNumbers(lambda, fmt::format("{}: --lambda", command));
    if (lambda_values.size() == 1) {
      options.stage.ridge_lambda = lambda_values[0];
    } else {
      GOMBF_CHECK(kind == RegressorKind::kGombf,
                  "{}: several --lambda values are for --regressor gombf (ESR has no ridge step)", command);
      options.stage.ridge_lambda_candidates = lambda_values;
    }
  }
  if (!leaf_precision.empty()) options.stage.leaf_precision = ParseLeafPrecision(leaf_precision);
  if (starts.empty()) return;
  const auto counts = SplitCommaList(starts);
  GOMBF_CHECK(counts.size() == 3, "{}: --starts wants three counts E,R,T (got \"{}\")", command, starts);
  try {
    options.random_expression_starts = std::stoi(counts[0]);
    options.random_rotation_starts = std::stoi(counts[1]);
    options.random_translation_starts = std::stoi(counts[2]);
  } catch (const std::exception&) {
    Fail("{}: --starts wants three integers E,R,T (got \"{}\")", command, starts);
  }
}

void AddStageOptions(CLI::App* command, StageOptions& options) {
  command->add_option("--depth", options.depth, "Fern depth F (2^F leaves)")->check(IntegerIn(1, 12));
  command->add_option("--shrinkage", options.shrinkage, "Leaf shrinkage β (leaf = Σ residual / (|leaf| + β))")
      ->check(NumberIn(0, 1e9));
}

void AddCascadeSizeOptions(CLI::App* command, CascadeOptions& options, CascadeFlags& flags, bool with_regressor) {
  command->add_option("--stages", options.stages, "Cascade stages T (the paper: 10)")
      ->capture_default_str()
      ->check(IntegerIn(1, 1000));
  command
      ->add_option("--ferns", flags.ferns,
                   with_regressor ? "Ferns per modality for gombf (default 80), in total for esr (default 320)"
                                  : "Ferns per modality K")
      ->check(IntegerIn(1, 10000));
  command->add_option("--features", options.num_features, "Shape-indexed feature points M per stage")
      ->check(IntegerIn(2, 65535));
}

void AddCascadeOptions(CLI::App* command, CascadeOptions& options, CascadeFlags& flags) {
  command->add_option("--regressor", flags.regressor, "gombf (modular ferns + global ridge) or esr (one boosted ferns)")
      ->check(CLI::IsMember({"gombf", "esr"}));
  AddCascadeSizeOptions(command, options, flags, true);
  AddStageOptions(command, options.stage);
  command
      ->add_option("--lambda", flags.lambda,
                   "Relative ridge λ of the global leaf optimisation (gombf); a list such as 1,3,10,30 lets every "
                   "stage choose the one with the lowest --validation error")
      ->default_str(fmt::format("{}", options.stage.ridge_lambda))
      ->check(NumberListIn(0, 1e9, true));
  command
      ->add_option("--lambda-displacement", options.stage.displacement_ridge_lambda,
                   "Relative ridge λ of the 2D displacements D alone (gombf, with one --lambda; costs one more "
                   "factorisation per stage; 0: D takes --lambda)")
      ->capture_default_str()
      ->check(NumberIn(0, 1e9));
  command
      ->add_option(
          "--leaf-precision", flags.leaf_precision,
          "Leaf values as stored and summed: int16 (the default), int8 (half the tracker's size, a few percent "
          "faster per frame, a little less accurate) or float32")
      ->default_str(std::string(LeafPrecisionName(options.stage.leaf_precision)))
      ->check(CLI::IsMember({"float32", "int16", "int8"}));
  command->add_option("--starts", flags.starts, "Starts per image: random expression, rotation, translation (E,R,T)")
      ->check(IntegerListIn(0, 10000, 3, 3));
  command
      ->add_option("--rotation-sigma", options.rotation_sigma_deg, "σ of the rotation starts, degrees per Euler angle")
      ->check(NumberIn(0, 90));
  command->add_option("--translation-sigma", options.translation_sigma_cm, "σ of the x/y translation starts, cm")
      ->check(NumberIn(0, 100));
  command
      ->add_option("--depth-sigma", options.translation_depth_sigma_fraction,
                   "σ of the depth starts, a share of the depth")
      ->check(NumberIn(0, 0.99));
  command
      ->add_option("--expression-start-pose", options.expression_start_pose_fraction,
                   "Random-expression starts also get pose noise at this share of the σs (0: exact pose, the paper)")
      ->check(NumberIn(0, 2));
  command->add_option("--feature-radius", options.feature_radius, "Feature sampling radius, outer-eye distances")
      ->check(NumberIn(0, 10));
  command->add_option("--seed", options.seed, "Seed of every random choice (same seed: same file, any thread count)")
      ->check(Seed());
}

void ScaledViewFlags::Apply(ScaledViewOptions& views, uint64_t seed, std::string_view command) const {
  const std::vector<double> range = ParsePositiveNumbers(train_eye_px, fmt::format("{}: --train-eye-px", command));
  GOMBF_CHECK(range.size() == 2, "{}: --train-eye-px wants MIN,MAX (got \"{}\")", command, train_eye_px);
  views.min_eye_px = range[0];
  views.max_eye_px = range[1];
  views.seed = seed;
}

void AddScaledViewOptions(CLI::App* command, ScaledViewOptions& views, ScaledViewFlags& flags) {
  command
      ->add_option("--scale-copies", views.copies,
                   "Down-scaled views added per training image (0: each image replaced by one)")
      ->capture_default_str()
      ->check(IntegerIn(0, 16));
  command
      ->add_option("--train-eye-px", flags.train_eye_px,
                   "MIN,MAX outer-eye distance of the down-scaled views, px (log-uniform; never enlarged)")
      ->capture_default_str()
      ->check(NumberListIn(8, 10000, false, 2, 2));
  command->add_flag("--no-scaled-views", flags.none, "Train on the images at their own size only");
}

void AddPhotometricViewOptions(CLI::App* command, PhotometricViewOptions& options) {
  command
      ->add_option("--photometric-share", options.share,
                   "Share of the training views degraded like a webcam frame: contrast, blur, noise, JPEG (0: none)")
      ->capture_default_str()
      ->check(NumberIn(0, 1));
  command->add_option("--photometric-contrast", options.max_contrast_change, "Degraded views: largest contrast change")
      ->capture_default_str()
      ->check(NumberIn(0, 0.99));
  command->add_option("--photometric-blur", options.max_blur_sigma, "Degraded views: largest Gaussian blur σ, px")
      ->capture_default_str()
      ->check(NumberIn(0, 10));
  command->add_option("--photometric-noise", options.max_noise_sigma, "Degraded views: largest noise σ, grey levels")
      ->capture_default_str()
      ->check(NumberIn(0, 64));
  command
      ->add_option("--photometric-jpeg", options.min_jpeg_quality,
                   "Degraded views: lowest JPEG quality (uniform up to 95; 100: no re-encoding)")
      ->capture_default_str()
      ->check(IntegerIn(1, 100));
}

}  // namespace gombf::cli
