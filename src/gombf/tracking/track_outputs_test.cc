#include "gombf/tracking/track_outputs.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "gombf/core/error.h"
#include "gombf/io/pts.h"
#include "testing/stand_in_face_models.h"
#include "test_support.h"

namespace gombf {
namespace {

std::vector<std::string> ReadLines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

FrameResult TrackedFrame(const FaceModel& model, int64_t number) {
  FrameResult frame;
  frame.frame_number = number;
  frame.timestamp_ms = 40.0 * (number - 1);
  frame.success = true;
  frame.source = ResultOrigin::kTracked;
  frame.confidence = 0.93;
  frame.confidence_known = true;
  frame.motion = MotionVector(model.num_expressions());
  frame.motion.expression()[2] = 0.25;
  frame.motion.rotation() << Radians(10), Radians(-5), Radians(2);
  frame.motion.translation_cm() << 1, -2, 55;
  for (int i = 0; i < kNumLandmarks; ++i) frame.landmarks_px.col(i) << 100 + i, 200 + 0.5 * i;
  return frame;
}

TEST(TrackOutputs, CsvHasOneWellFormedRowPerFrame) {
  const FaceModel model = testing::TinyTestFaceModel();
  const auto dir = testing::ScratchDir("track_outputs_csv");
  {
    TrackOutputs outputs({.dir = dir, .write_pts = true, .obj_every = 2}, model);
    outputs.WriteFrame(TrackedFrame(model, 1), Eigen::VectorXd::Zero(model.num_identities()));
    FrameResult lost;
    lost.frame_number = 2;
    lost.timestamp_ms = 40;
    lost.confidence = 0.12;
    lost.confidence_known = true;
    outputs.WriteFrame(lost, Eigen::VectorXd::Zero(model.num_identities()));
    FrameResult none;
    none.frame_number = 3;
    outputs.WriteFrame(none, Eigen::VectorXd::Zero(model.num_identities()));
    outputs.WriteFrame(TrackedFrame(model, 4), Eigen::VectorXd::Zero(model.num_identities()));
    outputs.WriteFrame(TrackedFrame(model, 5), Eigen::VectorXd::Zero(model.num_identities()));
    // Rows are on disk before Close (flushed per frame): the file is complete up to the last frame.
    EXPECT_EQ(ReadLines(dir / "tracking.csv").size(), 6u);
    outputs.Close();
  }
  const auto lines = ReadLines(dir / "tracking.csv");
  ASSERT_EQ(lines.size(), 6u);
  const auto header = SplitCsv(lines[0]);
  const size_t columns = 11 + model.num_expressions() + 2 * kNumLandmarks;
  ASSERT_EQ(header.size(), columns);
  EXPECT_EQ(header[0], "frame");
  EXPECT_EQ(header[11], "expr0");
  EXPECT_EQ(header[11 + model.num_expressions()], "x_0");
  EXPECT_EQ(header.back(), "y_67");
  for (size_t r = 1; r < lines.size(); ++r) EXPECT_EQ(SplitCsv(lines[r]).size(), columns) << lines[r];

  const auto tracked = SplitCsv(lines[1]);
  EXPECT_EQ(tracked[0], "1");
  EXPECT_EQ(tracked[2], "1");
  EXPECT_EQ(tracked[4], "tracked");
  EXPECT_NEAR(std::stod(tracked[5]), 10.0, 1e-3);   // yaw in degrees
  EXPECT_NEAR(std::stod(tracked[10]), 55.0, 1e-3);  // tz
  EXPECT_NEAR(std::stod(tracked[11 + 2]), 0.25, 1e-5);
  EXPECT_NEAR(std::stod(tracked[11 + model.num_expressions() + 67]), 167.0, 1e-3);  // x_67
  EXPECT_NEAR(std::stod(tracked.back()), 233.5, 1e-3);                              // y_67

  const auto lost = SplitCsv(lines[2]);
  EXPECT_EQ(lost[2], "0");
  EXPECT_EQ(lost[3], "0.1200");
  EXPECT_EQ(lost[4], "none");
  for (size_t c = 5; c < columns; ++c) EXPECT_EQ(lost[c], "") << header[c];
  EXPECT_EQ(SplitCsv(lines[3])[3], "");  // no candidate: confidence empty too

  // .pts only for tracked frames, 300VW numbering; meshes every 2nd tracked frame (1st, 3rd: frames 1, 5).
  EXPECT_TRUE(std::filesystem::exists(dir / "landmarks/000001.pts"));
  EXPECT_FALSE(std::filesystem::exists(dir / "landmarks/000002.pts"));
  EXPECT_TRUE(std::filesystem::exists(dir / "landmarks/000004.pts"));
  EXPECT_TRUE(ReadPts(dir / "landmarks/000004.pts").isApprox(TrackedFrame(model, 4).landmarks_px));
  EXPECT_TRUE(std::filesystem::exists(dir / "meshes/000001.obj"));
  EXPECT_FALSE(std::filesystem::exists(dir / "meshes/000004.obj"));
  EXPECT_TRUE(std::filesystem::exists(dir / "meshes/000005.obj"));
}

TEST(TrackOutputs, ObjInCameraFrameIsThePosedMesh) {
  const FaceModel model = testing::TinyTestFaceModel();
  const auto dir = testing::ScratchDir("track_outputs_obj");
  const FrameResult frame = TrackedFrame(model, 1);
  const Eigen::VectorXd identity = Eigen::VectorXd::Constant(model.num_identities(), 0.3);
  WriteMeshObj(dir / "cam.obj", model, identity, frame.motion, MeshFrame::kCamera);
  WriteMeshObj(dir / "model.obj", model, identity, frame.motion, MeshFrame::kModel);
  auto first_vertex = [](const std::filesystem::path& path) {
    for (const auto& line : ReadLines(path))
      if (line.rfind("v ", 0) == 0) {
        std::stringstream s(line.substr(2));
        Eigen::Vector3d v;
        s >> v.x() >> v.y() >> v.z();
        return v;
      }
    return Eigen::Vector3d(Eigen::Vector3d::Constant(NAN));
  };
  const Eigen::Vector3d in_model = first_vertex(dir / "model.obj");
  const Eigen::Vector3d in_cam = first_vertex(dir / "cam.obj");
  const Eigen::Vector3d expected =
      frame.motion.R_cam_from_model() * in_model + Eigen::Vector3d(frame.motion.translation_cm());
  EXPECT_LT((in_cam - expected).norm(), 1e-3);
  const Eigen::Vector3f truth =
      model.Vertices(identity.cast<float>(), Eigen::VectorXd(frame.motion.expression()).cast<float>()).col(0);
  EXPECT_LT((in_model - truth.cast<double>()).norm(), 1e-4);
  int faces = 0;
  for (const auto& line : ReadLines(dir / "model.obj")) faces += line.rfind("f ", 0) == 0;
  EXPECT_EQ(faces, model.num_triangles());
}

TEST(TrackOutputs, JsonFilesAndBadInput) {
  const FaceModel model = testing::TinyTestFaceModel();
  const auto dir = testing::ScratchDir("track_outputs_json");
  TrackOutputs outputs({.dir = dir}, model);
  outputs.WriteIdentity(Eigen::VectorXd::Constant(model.num_identities(), 0.5), PinholeCamera::Default(640, 480),
                        "t.gmbf", {1});
  TrackingSummary summary;
  summary.frames = 10;
  summary.tracked = 8;
  summary.decode.Add(0.01);
  summary.regression.Add(0.02);
  outputs.WriteSummary(summary, {{"input", "clip.mpg"}});
  std::ifstream identity(dir / "identity.json");
  const auto id = nlohmann::json::parse(identity);
  EXPECT_EQ(id["identity"].size(), static_cast<size_t>(model.num_identities()));
  EXPECT_EQ(id["camera"]["focal_length_px"], 1000.0);
  EXPECT_EQ(id["model_fingerprint"], fmt::format("{:016x}", model.Fingerprint()));
  std::ifstream summary_file(dir / "summary.json");
  const auto s = nlohmann::json::parse(summary_file);
  EXPECT_EQ(s["frames"], 10);
  EXPECT_NEAR(s["share_tracked"].get<double>(), 0.8, 1e-12);
  EXPECT_EQ(s["input"], "clip.mpg");
  EXPECT_NEAR(s["parts"]["regression"]["fps"].get<double>(), 50.0, 1e-9);
  // The fingerprint the model file stores is written as given (it is not computed again).
  const auto stored_dir = testing::ScratchDir("track_outputs_stored_fingerprint");
  TrackOutputs({.dir = stored_dir, .model_fingerprint = 0x0123456789abcdefull}, model)
      .WriteIdentity(Eigen::VectorXd::Zero(model.num_identities()), PinholeCamera::Default(640, 480), "t.gmbf", {1});
  std::ifstream stored_identity(stored_dir / "identity.json");
  EXPECT_EQ(nlohmann::json::parse(stored_identity)["model_fingerprint"], "0123456789abcdef");
  EXPECT_THROW(TrackOutputs({.dir = ""}, model), Error);
  EXPECT_THROW(TrackOutputs({.dir = dir, .obj_every = -1}, model), Error);
  EXPECT_THROW(ParseMeshFrame("world"), Error);
  // A file where the folder should be.
  EXPECT_THROW(TrackOutputs({.dir = dir / "identity.json"}, model), Error);
}

}  // namespace
}  // namespace gombf
