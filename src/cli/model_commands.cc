// `gombf model import-ict` and `gombf model info`.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli/command_registry.h"
#include "cli/option_ranges.h"
#include "cli/output_options.h"
#include "cli/list_options.h"
#include "gombf/core/stopwatch.h"
#include "gombf/model/ict_import.h"
#include "gombf/model/model_file.h"

namespace gombf::cli {

namespace {

void PrintModelInfo(const std::filesystem::path& path, const FaceModel& model, double load_ms) {
  fmt::print("file:         {} ({:.1f} MB, format GOMBFGFM version {}, loaded in {:.1f} ms)\n", path.string(),
             std::filesystem::file_size(path) / 1e6, kFaceModelVersion, load_ms);
  fmt::print("source:       {}\n", model.source_description);
  fmt::print("fingerprint:  {:016x}\n", model.Fingerprint());
  fmt::print("vertices:     {}\n", model.num_vertices());
  fmt::print("triangles:    {}\n", model.num_triangles());
  fmt::print("uvs:          {}\n", model.uvs.cols());
  fmt::print("identities:   {}\n", model.num_identities());
  fmt::print("expressions:  {}\n", model.num_expressions());
  for (int i = 0; i < model.num_expressions(); ++i) fmt::print("  {:2d} {}\n", i, model.expression_names[i]);
  fmt::print("parts:        {}\n", model.parts.size());
  for (const auto& part : model.parts)
    fmt::print("  {:<18} vertices [{}, {})\n", part.name, part.first_vertex, part.first_vertex + part.vertex_count);
  fmt::print("landmarks:    {} vertex ids (iBUG order, point 1 first)\n", kNumLandmarks);
  for (int row = 0; row < kNumLandmarks; row += 17)
    fmt::print("  {:2d}-{:2d}: {}\n", row + 1, std::min(row + 17, kNumLandmarks),
               fmt::join(model.landmark_vertex_ids.begin() + row,
                         model.landmark_vertex_ids.begin() + std::min(row + 17, kNumLandmarks), " "));
  const auto& X = model.neutral_vertices;
  fmt::print("outer eye corners: {:.2f} cm apart\n", (X.col(model.landmark_vertex_ids[kRightEyeOuterCorner]) -
                                                      X.col(model.landmark_vertex_ids[kLeftEyeOuterCorner]))
                                                         .norm());
  fmt::print("contour lines: {}\n", model.contour_lines.size());
  for (const auto& line : model.contour_lines)
    fmt::print("  point {:2d}: {:2d} candidates: {}\n", line.landmark + 1, line.vertex_ids.size(),
               fmt::join(line.vertex_ids, " "));
}

const CommandRegistration registration(20, [](CLI::App& app) {
  CLI::App* group = GroupCommand(app, "model", "Face model: import and inspect");

  auto import_dir = std::make_shared<std::string>();
  auto output = std::make_shared<std::string>();
  auto parts = std::make_shared<std::string>();
  auto identities = std::make_shared<int>(IctImportOptions{}.max_identities);
  auto threads = std::make_shared<int>(0);
  CLI::App* import = group->add_subcommand("import-ict", "Import the ICT-FaceKit light model into a .gfm file");
  import->add_option("dir", *import_dir, "ICT-FaceKit root (holding FaceXModel/) or FaceXModel itself")->required();
  import->add_option("-o,--output", *output, "Output .gfm file")->required();
  import->add_option("--parts", *parts,
                     fmt::format("Comma-separated ICT geometry names to keep (default \"{}\"; Face is always kept)",
                                 fmt::join(IctImportOptions{}.parts, ",")));
  import->add_option("--identities", *identities, "Use the first N identity shapes (0..100)")->check(IntegerIn(0, 100));
  AddThreadsOption(import, *threads);
  import->callback([=] {
    CheckOutputFile(*output, "--output", {*import_dir});
  IctImportOptions options;
  if (!parts->empty()) options.parts = SplitCommaList(*parts);
  options.max_identities = *identities;
  options.threads = *threads;
  const Stopwatch clock;
  const FaceModel model = ImportIctModel(*import_dir, options);
  const double import_s = clock.WallSeconds();
  WriteFaceModel(*output, model);
  fmt::print(
      "imported {} vertices, {} triangles, {} identities, {} expressions in {:.2f} s -> {} (fingerprint {:016x})\n",
      model.num_vertices(), model.num_triangles(), model.num_identities(), model.num_expressions(), import_s, *output,
      model.Fingerprint());
});

auto info_file = std::make_shared<std::string>();
CLI::App* info = group->add_subcommand("info", "Print a .gfm face model's contents");
info->add_option("file", *info_file, "A .gfm file")->required();
info->callback([=] {
  const Stopwatch clock;
  const FaceModel model = ReadFaceModel(*info_file);
  const double load_ms = clock.WallMilliseconds();
  PrintModelInfo(*info_file, model, load_ms);
});
});

}  // namespace

}  // namespace gombf::cli
