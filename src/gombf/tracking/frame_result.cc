#include "gombf/tracking/frame_result.h"

#include <fmt/format.h>

#include <ctime>

#include "gombf/core/enum_names.h"

namespace gombf {

namespace {
constexpr std::array<EnumName<ResultOrigin>, 3> kResultOriginNames{
    {{ResultOrigin::kNone, "none"}, {ResultOrigin::kTracked, "tracked"}, {ResultOrigin::kInitialized, "initialised"}}};
}  // namespace

std::string_view ResultOriginName(ResultOrigin source) { return NameOf(kResultOriginNames, source); }

namespace {
nlohmann::json PartJson(const PartTiming& part) {
  return {{"seconds", part.seconds},
          {"cpu_seconds", part.cpu_seconds},
          {"frames", part.frames},
          {"ms_per_frame", part.ms_per_frame()},
          {"cpu_ms_per_frame", part.cpu_ms_per_frame()},
          {"fps", part.fps()}};
}
}  // namespace

nlohmann::json SummaryToJson(const TrackingSummary& s) {
  return {{"frames", s.frames},
          {"tracked", s.tracked},
          {"share_tracked", s.share_tracked()},
          {"initialised_frames", s.initialized_frames},
          {"reinitialisations", s.reinitializations},
          {"detection_attempts", s.detection_attempts},
          {"losses", s.losses},
          {"false_starts", s.false_starts},
          {"mirror_averaged", s.mirror_averaged},
          {"interrupted", s.interrupted},
          {"wall_seconds", s.wall_seconds},
          {"overall_fps", s.wall_seconds > 0 ? s.frames / s.wall_seconds : 0.0},
          {"steady_fps", s.steady_fps()},
          {"parts",
           {{"decode", PartJson(s.decode)},
            {"regression", PartJson(s.regression)},
            {"init", PartJson(s.init)},
            {"verification", PartJson(s.verification)},
            {"calibration", PartJson(s.calibration)},
            {"mirror", PartJson(s.mirror)},
            {"writing", PartJson(s.writing)},
            {"overlay", PartJson(s.overlay)},
            {"steady", PartJson(s.steady)}}}};
}

std::string FormatSummary(const TrackingSummary& s) {
  std::string text = fmt::format(
      "frames {}, tracked {} ({:.1f}%), initialised {}, re-initialisations {}, detector calls {}, losses {} "
      "(false starts {}){}\n",
      s.frames, s.tracked, 100.0 * s.share_tracked(), s.initialized_frames, s.reinitializations, s.detection_attempts,
      s.losses, s.false_starts, s.interrupted ? " (interrupted)" : "");
  // A tracker inside another (the mirrored track) has no loop of its own: no wall time to report.
  if (s.wall_seconds > 0)
    text += fmt::format("wall {:.2f} s: {:.1f} fps overall, {:.1f} fps steady (initialisation frames aside)\n",
                        s.wall_seconds, s.frames / s.wall_seconds, s.steady_fps());
  auto line = [&](const char* name, const PartTiming& p) {
    if (p.frames == 0) return;
    text += fmt::format("  {:<10} {:7.3f} ms/frame  {:8.1f} fps  (cpu {:6.3f} ms/frame; {} frames, {:.2f} s)\n", name,
                        p.ms_per_frame(), p.fps(), p.cpu_ms_per_frame(), p.frames, p.seconds);
  };
  line("decode", s.decode);
  line("regression", s.regression);
  line("init", s.init);
  line("verify", s.verification);
  line("calibrate", s.calibration);
  line("mirror", s.mirror);
  line("writing", s.writing);
  line("overlay", s.overlay);
  line("steady", s.steady);
  return text;
}

}  // namespace gombf
