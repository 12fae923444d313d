// `gombf tracker-convert`: a trained tracker with its leaves stored at a coarser precision and/or only its
// first stages. int16 → int8 halves the leaf tables (the file and what start-up copies), and the frame's
// leaf sums read half the bytes; the leaves are rounded once more, so the tracking is a little less
// accurate. `--stages N` keeps the first N stages: a cheaper frame without the last small corrections
// (README, "Speed").
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>

#include "cli/command_registry.h"
#include "gombf/core/error.h"
#include "gombf/core/output_paths.h"
#include "gombf/regression/tracker_file.h"

namespace gombf::cli {

namespace {

struct TrackerConvertArgs {
  std::string tracker, out, leaf_precision;
  int stages = 0;  // 0: all
};

void RunTrackerConvert(const TrackerConvertArgs& args) {
  GOMBF_CHECK(!args.leaf_precision.empty() || args.stages > 0,
              "tracker-convert: nothing to convert (give --leaf-precision, --stages or both)");
  CheckOutputFile(args.out, "--out", {args.tracker});
  TrainedTracker tracker = ReadTrackerFile(args.tracker);
  const LeafPrecision stored = tracker.cascade.options().stage.leaf_precision;
  const LeafPrecision precision = args.leaf_precision.empty() ? stored : ParseLeafPrecision(args.leaf_precision);
  GOMBF_CHECK(CanRequantize(stored, precision),
              "tracker-convert: {} has {} leaves; {} is finer, and re-quantising cannot restore what the rounding "
              "took (give {} or a coarser one)",
              args.tracker, LeafPrecisionName(stored), LeafPrecisionName(precision), LeafPrecisionName(stored));
  const int stored_stages = tracker.cascade.num_stages();
  GOMBF_CHECK(args.stages <= stored_stages, "tracker-convert: --stages {}: {} has {} stages (give at most {})",
              args.stages, args.tracker, stored_stages, stored_stages);
  if (args.stages > 0) tracker = TrackerWithFirstStages(tracker, args.stages);
  if (precision != stored) tracker = TrackerWithLeafPrecision(tracker, precision);
  WriteTrackerFile(args.out, tracker);
  const std::string stages_part =
      args.stages > 0 ? fmt::format(", {} → {} stages", stored_stages, tracker.cascade.num_stages()) : "";
  fmt::print("wrote {}: {} → {} leaves{}, {:.1f} → {:.1f} MB\n", args.out, LeafPrecisionName(stored),
             LeafPrecisionName(precision), stages_part,
             static_cast<double>(std::filesystem::file_size(args.tracker)) / 1e6,
             static_cast<double>(std::filesystem::file_size(args.out)) / 1e6);
}

const CommandRegistration registration(56, [](CLI::App& app) {
  auto args = std::make_shared<TrackerConvertArgs>();
  CLI::App* convert = app.add_subcommand(
      "tracker-convert",
      "Store a .gmbf tracker's leaves at a coarser precision (int16 → int8: half the size) and/or keep its first "
      "stages only (--stages: a cheaper frame)");
  convert->add_option("tracker", args->tracker, "A .gmbf tracker (or checkpoint)")->required();
  convert
      ->add_option("--leaf-precision", args->leaf_precision,
                   "int8, int16 or float32 (not finer than the tracker's; default: the tracker's)")
      ->check(CLI::IsMember({"float32", "int16", "int8"}));
  convert->add_option("--stages", args->stages, "Keep the first N stages (default: all)")->check(CLI::PositiveNumber);
  convert->add_option("-o,--out", args->out, "The converted tracker (.gmbf; written atomically)")->required();
  convert->callback([args] { RunTrackerConvert(*args); });
});

}  // namespace

}  // namespace gombf::cli
