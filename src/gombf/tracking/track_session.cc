#include "gombf/tracking/track_session.h"

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <optional>

#include "gombf/core/error.h"
#include "gombf/core/progress.h"
#include "gombf/io/video_folder.h"
#include "gombf/tracking/frame_prefetcher.h"

namespace gombf {

namespace {
using Clock = std::chrono::steady_clock;
double SecondsBetween(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
}  // namespace

TrackOverlay::TrackOverlay(const FaceModel& model) : model_(model), wireframe_(FaceWireframe::Build(model)) {
  vertices_in_cam_ = Eigen::Matrix3Xf::Zero(3, model.num_vertices());
}

void TrackOverlay::Draw(cv::Mat& image, const FrameResult& result, const Eigen::VectorXd& identity,
                        const PinholeCamera& camera, double fps) const {
  std::string status = fmt::format("#{}", result.frame_number);
  if (result.success) {
    // Only the wireframe's representative vertices are evaluated (a few hundred of the model's tens of
    // thousands): FaceWireframe::Draw reads no other column.
    const Eigen::Matrix3f R = result.motion.R_cam_from_model().cast<float>();
    const Eigen::Vector3f t = Eigen::Vector3d(result.motion.translation_cm()).cast<float>();
    const Eigen::VectorXf alpha = identity.cast<float>();
    const Eigen::VectorXf delta = Eigen::VectorXd(result.motion.expression()).cast<float>();
    const int m_id = std::min<int>(alpha.size(), model_.num_identities());
    for (const int v : wireframe_.vertex_ids()) {
      Eigen::Vector3f p = model_.neutral_vertices.col(v);
      p.noalias() += model_.identity_basis.middleRows<3>(3 * v).leftCols(m_id) * alpha.head(m_id);
      p.noalias() += model_.expression_basis.middleRows<3>(3 * v) * delta;
      vertices_in_cam_.col(v) = R * p + t;
    }
    wireframe_.Draw(image, vertices_in_cam_, camera);
    DrawLandmarks(image, result.landmarks_px);
    status += fmt::format("  {}  conf {:.2f}", ResultOriginName(result.source), result.confidence);
  } else {
    status += "  no face";
    if (result.confidence_known) status += fmt::format(" (conf {:.2f})", result.confidence);
  }
  if (fps >= 0) status += fmt::format("  {:.0f} fps", fps);
  const cv::Scalar colour = result.success ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255);
  cv::putText(image, status, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(image, status, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, colour, 1, cv::LINE_AA);
}

void TrackSessionOptions::Validate() const {
  outputs.Validate();
  GOMBF_CHECK(max_frames == -1 || max_frames > 0, "track: --max-frames must be positive (got {})", max_frames);
  GOMBF_CHECK(prefetch_frames >= 1, "track: prefetch must be >= 1 frame (got {})", prefetch_frames);
  if (smoothing) smoothing->Validate();
  GOMBF_CHECK(neutral_frames >= 0, "track: --neutral-frames must be at least 0 (got {})", neutral_frames);
  GOMBF_CHECK(!(neutral_frames > 0 && neutral),
              "track: give --neutral-frames N (record) or --neutral FILE (read), not both");
  GOMBF_CHECK(neutral_save.empty() || neutral_frames > 0,
              "track: --neutral-save needs --neutral-frames N (what to record)");
  if (neutral) neutral->Validate("track: --neutral");
}

void CheckDisplayAvailable() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  GOMBF_CHECK((x11 && *x11) || (wayland && *wayland),
              "--show needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; use --overlay to write "
              "overlay.mp4 instead");
}

TrackingSummary RunTrackSession(FrameSource& source, FaceTracker& tracker, const FaceModel& model,
                                const TrackSessionOptions& options) {
  options.Validate();
  if (options.show) CheckDisplayAvailable();
  TrackOutputs outputs(options.outputs, model);
  std::optional<TrackOverlay> overlay;
  if (options.overlay_video || options.show) overlay.emplace(model);
  cv::VideoWriter overlay_writer;
  const std::string window = "gombf track";
  if (options.show) cv::namedWindow(window, cv::WINDOW_AUTOSIZE);

  const int64_t announced = source.FrameCount();
  const int64_t expected = options.max_frames > 0 && announced > 0
                               ? std::min(announced, options.max_frames)
                               : (options.max_frames > 0 ? options.max_frames : announced);
  std::optional<Progress> progress;
  if (!options.quiet && expected > 0) progress.emplace("tracking", static_cast<size_t>(expected));

  // Post-processing (smoothing, then the rest-face calibration) of what every output gets.
  std::optional<OutputSmoother> smoother;
  if (options.smoothing) smoother.emplace(*options.smoothing);
  std::optional<NeutralCalibration> calibration;
  if (options.neutral) {
    options.neutral->CheckNames(model.expression_names, "track: --neutral");
    calibration.emplace(*options.neutral);
  } else if (options.neutral_frames > 0) {
    calibration.emplace(model.expression_names, options.neutral_frames);
  }
  bool neutral_saved = false;
  auto save_neutral = [&] {
    if (neutral_saved || options.neutral_save.empty() || !calibration || calibration->frames_recorded() == 0) return;
    WriteNeutralFaceFile(options.neutral_save, calibration->neutral());
    neutral_saved = true;
    spdlog::info("rest face of {} frames written to {}", calibration->frames_recorded(), options.neutral_save.string());
  };

  FramePrefetcher prefetcher(source, options.prefetch_frames);
  bool identity_written = false;
  std::exception_ptr source_error;
  const auto loop_start = Clock::now();
  auto frame_start = loop_start;
  double frame_cpu_start = ThreadCpuSeconds();
  double recent_fps = -1;
  Frame frame;
  for (;;) {
    if (options.max_frames > 0 && tracker.summary().frames >= options.max_frames) break;
    bool got = false;
    try {
      got = prefetcher.Next(frame);
    } catch (...) {
      source_error = std::current_exception();  // handled after the outputs are closed
    }
    if (!got) break;
    const int64_t attempts_before = tracker.summary().detection_attempts;
    FrameResult result = tracker.Track(frame.image_bgr, frame.timestamp_ms, FrameNumber(frame));
    const bool initializer_ran = tracker.summary().detection_attempts != attempts_before;
    if (smoother) result = smoother->Apply(result, frame.timestamp_ms);
    if (calibration) {
      result = calibration->Apply(result);
      if (!calibration->recording()) save_neutral();
    }

    const auto write_start = Clock::now();
    const double write_cpu_start = ThreadCpuSeconds();
    if (!identity_written && tracker.identity_final()) {
      outputs.WriteIdentity(tracker.identity(), tracker.camera(), options.tracker_file, tracker.identity_frames());
      identity_written = true;
    }
    outputs.WriteFrame(result, tracker.identity());
    for (FrameSink* sink : options.sinks) sink->Consume(result);
    const auto write_end = Clock::now();
    const double write_cpu_end = ThreadCpuSeconds();
    tracker.summary().writing.Add(SecondsBetween(write_start, write_end), write_cpu_end - write_cpu_start);

    if (overlay) {
      cv::Mat drawn = frame.image_bgr;  // the frame is ours: draw in place
      overlay->Draw(drawn, result, tracker.identity(), tracker.camera(), options.show ? recent_fps : -1);
      if (options.overlay_video) {
        if (!overlay_writer.isOpened()) {
          const auto path = options.outputs.dir / kOverlayVideoTemporaryName;  // renamed once closed
          const double fps = source.FramesPerSecond() > 0 ? source.FramesPerSecond() : 25.0;
          overlay_writer.open(path.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, drawn.size());
          GOMBF_CHECK(overlay_writer.isOpened(), "track: cannot write {} (no mp4v encoder?)", path.string());
        }
        overlay_writer.write(drawn);
      }
      if (options.show) {
        cv::imshow(window, drawn);
        const int key = cv::waitKey(1);
        if (key == 'q' || key == 27) {
          spdlog::info("window closed by key; stopping");
          tracker.summary().interrupted = true;
        }
      }
      tracker.summary().overlay.Add(SecondsBetween(write_end, Clock::now()), ThreadCpuSeconds() - write_cpu_end);
    }
    const auto frame_end = Clock::now();
    const double frame_seconds = SecondsBetween(frame_start, frame_end);
    frame_start = frame_end;
    const double frame_cpu_end = ThreadCpuSeconds();
    if (!initializer_ran) tracker.summary().steady.Add(frame_seconds, frame_cpu_end - frame_cpu_start);
    frame_cpu_start = frame_cpu_end;
    recent_fps =
        recent_fps < 0 ? 1.0 / std::max(frame_seconds, 1e-6) : 0.9 * recent_fps + 0.1 / std::max(frame_seconds, 1e-6);
    if (progress) progress->Advance();
    if (InterruptRequested()) tracker.summary().interrupted = true;
    if (tracker.summary().interrupted) break;
  }
  if (progress) progress->Finish();
  TrackingSummary summary = tracker.summary();
  summary.wall_seconds = SecondsBetween(loop_start, Clock::now());
  summary.decode.seconds = prefetcher.decode_seconds();
  summary.decode.cpu_seconds = prefetcher.decode_cpu_seconds();
  summary.decode.frames = prefetcher.decoded_frames();
  bool overlay_complete = false;
  if (overlay_writer.isOpened()) {
    overlay_writer.release();  // writes the mp4 index: the file is playable from here on
    std::filesystem::rename(options.outputs.dir / kOverlayVideoTemporaryName, options.outputs.dir / kOverlayVideoName);
    overlay_complete = true;
  }
  if (options.show) cv::destroyWindow(window);
  if (!identity_written && tracker.has_identity())
    outputs.WriteIdentity(tracker.identity(), tracker.camera(), options.tracker_file, tracker.identity_frames());
  outputs.Close();
  if (calibration && calibration->recording() && !options.neutral_save.empty()) {
    if (calibration->frames_recorded() > 0)
      spdlog::warn("the rest face was recorded over {} frames with a face, not the {} asked for",
                   calibration->frames_recorded(), calibration->frames_to_record());
    else
      spdlog::warn("no frame with a face: no rest face recorded, {} not written", options.neutral_save.string());
    save_neutral();
  }
  nlohmann::json extra = {{"input", options.input_description},
                          {"tracker_file", options.tracker_file},
                          {"starts", tracker.options().starts},
                          {"confidence_threshold", tracker.options().confidence_threshold},
                          {"redetect_interval", tracker.options().redetect_interval},
                          {"redetect_max_interval", tracker.options().redetect_max_interval}};
  extra["smoothing"] = options.smoothing ? options.smoothing->ToJson() : nlohmann::json();
  if (calibration) {
    extra["neutral"] = {{"source", options.neutral ? "file" : "recorded"},
                        {"frames_to_record", calibration->frames_to_record()},
                        {"frames_recorded", calibration->frames_recorded()},
                        {"saved_to", neutral_saved ? options.neutral_save.string() : std::string()}};
  } else {
    extra["neutral"] = nullptr;
  }
  if (source_error) {
    try {
      std::rethrow_exception(source_error);
    } catch (const std::exception& e) {
      extra["source_error"] = e.what();
    }
  }
  // What the folder holds: the whole input (or --max-frames) only when neither a stop nor a broken
  // source cut the run short; every file named here is closed and under its final name.
  const bool complete = !summary.interrupted && !source_error;
  extra["complete"] = complete;
  nlohmann::json files = {{"tracking.csv", {{"rows", summary.frames}, {"complete", complete}}}};
  if (options.outputs.write_pts) files["landmarks"] = {{"files", summary.tracked}, {"complete", complete}};
  files["identity.json"] = {{"written", tracker.has_identity()}};
  if (options.overlay_video)
    files[kOverlayVideoName] = {{"written", overlay_complete}, {"complete", complete && overlay_complete}};
  extra["outputs"] = files;
  for (const FrameSink* sink : options.sinks) {
    if (nlohmann::json report = sink->Summary(); !report.is_null()) extra["streams"].push_back(std::move(report));
  }
  outputs.WriteSummary(summary, extra);
  if (source_error) std::rethrow_exception(source_error);
  return summary;
}

}  // namespace gombf
