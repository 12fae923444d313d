#include "gombf/tracking/track_outputs.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>

#include "gombf/core/binary_file.h"
#include "gombf/core/enum_names.h"
#include "gombf/core/error.h"
#include "gombf/io/pts.h"

namespace gombf {

std::vector<std::string> TrackingCsvWriter::Header(const std::vector<std::string>& expression_names) {
  std::vector<std::string> columns = {"frame", "timestamp_ms", "success", "confidence", "source", "yaw",
                                      "pitch", "roll",         "tx",      "ty",         "tz"};
  columns.insert(columns.end(), expression_names.begin(), expression_names.end());
  for (int i = 0; i < kNumLandmarks; ++i) columns.push_back(fmt::format("x_{}", i));
  for (int i = 0; i < kNumLandmarks; ++i) columns.push_back(fmt::format("y_{}", i));
  return columns;
}

TrackingCsvWriter::TrackingCsvWriter(const std::filesystem::path& path,
                                     const std::vector<std::string>& expression_names)
    : path_(path), num_expressions_(expression_names.size()) {
  for (const auto& name : expression_names)
    GOMBF_CHECK(name.find_first_of(",\"\n\r") == std::string::npos,
                "tracking CSV: expression name '{}' cannot be a CSV column name", name);
  file_ = std::fopen(path.c_str(), "w");
  GOMBF_CHECK(file_ != nullptr, "tracking CSV: cannot create {}: {}", path.string(), std::strerror(errno));
  const auto columns = Header(expression_names);
  line_ = fmt::format("{}\n", fmt::join(columns, ","));
  GOMBF_CHECK(std::fwrite(line_.data(), 1, line_.size(), file_) == line_.size() && std::fflush(file_) == 0,
              "tracking CSV: cannot write {}: {}", path.string(), std::strerror(errno));
}

TrackingCsvWriter::~TrackingCsvWriter() {
  if (file_) std::fclose(file_);
}

void TrackingCsvWriter::Close() {
  if (!file_) return;
  const int rc = std::fclose(file_);
  file_ = nullptr;
  GOMBF_CHECK(rc == 0, "tracking CSV: cannot close {}: {}", path_.string(), std::strerror(errno));
}

void TrackingCsvWriter::Write(const FrameResult& frame) {
  GOMBF_CHECK(file_ != nullptr, "tracking CSV: {} is closed", path_.string());
  fmt::memory_buffer out;
  auto it = std::back_inserter(out);
  fmt::format_to(it, "{},{:.3f},{},", frame.frame_number, frame.timestamp_ms, frame.success ? 1 : 0);
  if (frame.confidence_known) fmt::format_to(it, "{:.4f}", frame.confidence);
  fmt::format_to(it, ",{}", ResultOriginName(frame.source));
  const size_t value_columns = 6 + num_expressions_ + 2 * kNumLandmarks;
  if (frame.success) {
    GOMBF_CHECK(static_cast<size_t>(frame.motion.num_expressions()) == num_expressions_,
                "tracking CSV: frame {} has {} expressions, the header {}", frame.frame_number,
                frame.motion.num_expressions(), num_expressions_);
    const auto r = frame.motion.rotation();
    const auto t = frame.motion.translation_cm();
    fmt::format_to(it, ",{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}", Degrees(r[0]), Degrees(r[1]), Degrees(r[2]), t[0],
                   t[1], t[2]);
    const auto e = frame.motion.expression();
    for (int i = 0; i < e.size(); ++i) fmt::format_to(it, ",{:.5f}", e[i]);
    for (int i = 0; i < kNumLandmarks; ++i) fmt::format_to(it, ",{:.3f}", frame.landmarks_px(0, i));
    for (int i = 0; i < kNumLandmarks; ++i) fmt::format_to(it, ",{:.3f}", frame.landmarks_px(1, i));
  } else {
    out.append(std::string(value_columns, ','));
  }
  out.push_back('\n');
  GOMBF_CHECK(std::fwrite(out.data(), 1, out.size(), file_) == out.size() && std::fflush(file_) == 0,
              "tracking CSV: cannot write {}: {}", path_.string(), std::strerror(errno));
}

namespace {
constexpr std::array<EnumName<MeshFrame>, 2> kMeshFrameNames{
    {{MeshFrame::kCamera, "camera"}, {MeshFrame::kModel, "model"}}};
}  // namespace

std::string_view MeshFrameName(MeshFrame frame) { return NameOf(kMeshFrameNames, frame); }
MeshFrame ParseMeshFrame(std::string_view name) { return ValueNamed(kMeshFrameNames, name, "mesh frame"); }

void TrackOutputOptions::Validate() const {
  GOMBF_CHECK(!dir.empty(), "track outputs: no output folder given");
  GOMBF_CHECK(obj_every >= 0, "track outputs: --obj-every must be >= 0 (got {})", obj_every);
}

namespace {
std::filesystem::path PreparedDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  GOMBF_CHECK(!ec && std::filesystem::is_directory(dir), "track outputs: cannot create folder {}: {}", dir.string(),
              ec ? ec.message() : "exists and is not a folder");
  return dir;
}
}  // namespace

OutputFolderLayout TrackOutputLayout() {
  return {{"tracking.csv", "landmarks/", "meshes/", "identity.json", "summary.json", kOverlayVideoName,
           kOverlayVideoTemporaryName, "*.partial.*"}};
}

TrackOutputs::TrackOutputs(TrackOutputOptions options, const FaceModel& model)
    : options_((options.Validate(), std::move(options))),
      model_(model),
      csv_((ClearOwnedOutputs(options_.dir, TrackOutputLayout()), PreparedDir(options_.dir)) / "tracking.csv",
           model.expression_names) {
  // (An earlier run's frames are deleted first, so the folder never mixes two runs.)
  if (options_.write_pts) PreparedDir(options_.dir / "landmarks");
  if (options_.obj_every > 0) PreparedDir(options_.dir / "meshes");
}

std::filesystem::path TrackOutputs::PtsPath(const std::filesystem::path& dir, int64_t frame_number) {
  return dir / "landmarks" / fmt::format("{:06d}.pts", frame_number);
}

std::filesystem::path TrackOutputs::ObjPath(const std::filesystem::path& dir, int64_t frame_number) {
  return dir / "meshes" / fmt::format("{:06d}.obj", frame_number);
}

void TrackOutputs::WriteIdentity(const Eigen::VectorXd& identity, const PinholeCamera& camera,
                                 const std::string& tracker_file, const std::vector<int64_t>& identity_frames) {
  nlohmann::json json;
  json["identity"] = std::vector<double>(identity.data(), identity.data() + identity.size());
  json["camera"] = {{"focal_length_px", camera.focal_length_px},
                    {"cx", camera.cx},
                    {"cy", camera.cy},
                    {"width", camera.width},
                    {"height", camera.height}};
  json["model_fingerprint"] =
      fmt::format("{:016x}", options_.model_fingerprint ? *options_.model_fingerprint : model_.Fingerprint());
  json["model_source"] = model_.source_description;
  json["expression_names"] = model_.expression_names;
  json["tracker_file"] = tracker_file;
  json["identity_frames"] = identity_frames;
  WriteTextFileAtomically(options_.dir / "identity.json", json.dump(2) + "\n");
}

void TrackOutputs::WriteFrame(const FrameResult& frame, const Eigen::VectorXd& identity) {
  csv_.Write(frame);
  if (!frame.success) return;
  ++tracked_frames_;
  if (options_.write_pts) WritePts(PtsPath(options_.dir, frame.frame_number), frame.landmarks_px);
  if (options_.obj_every > 0 && (tracked_frames_ - 1) % options_.obj_every == 0)
    WriteMeshObj(ObjPath(options_.dir, frame.frame_number), model_, identity, frame.motion, options_.obj_frame);
}

void TrackOutputs::WriteSummary(const TrackingSummary& summary, const nlohmann::json& extra) {
  nlohmann::json json = SummaryToJson(summary);
  for (auto it = extra.begin(); it != extra.end(); ++it) json[it.key()] = it.value();
  WriteTextFileAtomically(options_.dir / "summary.json", json.dump(2) + "\n");
}

void WriteMeshObj(const std::filesystem::path& path, const FaceModel& model, const Eigen::VectorXd& identity,
                  const MotionVector& motion, MeshFrame frame) {
  const Eigen::Matrix3Xf vertices_in_model =
      model.Vertices(identity.cast<float>(), Eigen::VectorXd(motion.expression()).cast<float>());
  Eigen::Matrix3Xd vertices = vertices_in_model.cast<double>();
  if (frame == MeshFrame::kCamera) {
    vertices = motion.R_cam_from_model() * vertices;
    vertices.colwise() += Eigen::Vector3d(motion.translation_cm());
  }
  fmt::memory_buffer out;
  auto it = std::back_inserter(out);
  fmt::format_to(it, "# gombf tracked mesh, {} frame, centimetres\n", MeshFrameName(frame));
  for (int v = 0; v < vertices.cols(); ++v)
    fmt::format_to(it, "v {:.5f} {:.5f} {:.5f}\n", vertices(0, v), vertices(1, v), vertices(2, v));
  for (int f = 0; f < model.triangles.cols(); ++f)
    fmt::format_to(it, "f {} {} {}\n", model.triangles(0, f) + 1, model.triangles(1, f) + 1, model.triangles(2, f) + 1);
  WriteFileAtomically(path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(out.data()), out.size()));
}

}  // namespace gombf
