// `gombf track --vmc / --ifacialmocap` end to end: the streams received on 127.0.0.1 by the test, from a
// procedural face (tracked from its annotations, no Haar/dlib) and from a video without a face; bad
// destinations refused by name. The stand-in model carries ICT's 53 expression names (four of them move
// the procedural face, the rest are zero shapes) so it maps onto ARKit's 52 like the real model.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_run.h"
#include "gombf/io/pts.h"
#include "gombf/io/video_folder.h"
#include "gombf/model/arkit_blendshapes.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"
#include "testing/procedural_faces.h"
#include "gombf/regression/tracker_file.h"
#include "testing/procedural_video.h"
#include "test_support.h"
#include "udp_test_receiver.h"
#include "arkit_test_names.h"

namespace gombf {
namespace {

using testing::CliResult;
using testing::DecodeOscBundle;
using testing::RunGombf;
using testing::UdpTestReceiver;

// The procedural face with ICT's expression names: jawOpen, mouthSmile_L, browInnerUp_L and eyeBlink_L
// are its four shapes, the other 49 move nothing.
FaceModel IctNamedProceduralModel() {
  FaceModel model = testing::ProceduralFaceModel();
  const Eigen::MatrixXf four = model.expression_basis;
  const std::vector<std::string> moving = {"jawOpen", "mouthSmile_L", "browInnerUp_L", "eyeBlink_L"};
  model.expression_names = testing::IctNamesInArkitTableOrder();
  model.expression_basis.setZero(four.rows(), static_cast<Eigen::Index>(model.expression_names.size()));
  for (size_t e = 0; e < model.expression_names.size(); ++e) {
    const auto it = std::find(moving.begin(), moving.end(), model.expression_names[e]);
    if (it != moving.end()) model.expression_basis.col(static_cast<Eigen::Index>(e)) = four.col(it - moving.begin());
  }
  model.source_description = "procedural stand-in face model with ICT's expression names (cli/track_streams_test.cc)";
  model.Validate();
  return model;
}

struct Files {
  std::filesystem::path dir, model, tracker, faces, faceless;
};

const Files& SharedFiles() {
  static const Files files = [] {
    Files f;
    f.dir = testing::ScratchDir("cli_track_streams");
    const FaceModel model = IctNamedProceduralModel();
    f.model = f.dir / "face.gfm";
    f.tracker = f.dir / "t.gmbf";
    WriteFaceModel(f.model, model);
    WriteTrackerFile(f.tracker, testing::TrainTinyProceduralTracker(model, 30, 2));
    // 12 frames of the procedural face in the 300VW layout (imgs/ + annot/), for --init-from-annotations.
    const auto video = testing::MakeProceduralVideo(model, LandmarkBasis(model), 12, 160, 120, 9);
    f.faces = f.dir / "faces";
    std::filesystem::create_directories(f.faces / kFrameImagesFolder);
    std::filesystem::create_directories(f.faces / kAnnotationFolder);
    for (int i = 0; i < 12; ++i) {
      cv::imwrite((f.faces / kFrameImagesFolder / FrameFileName(i + 1, ".png")).string(), video.frames_bgr[i]);
      WritePts(f.faces / kAnnotationFolder / FrameFileName(i + 1, ".pts"), video.truth_landmarks[i]);
    }
    // 10 frames without a face.
    f.faceless = f.dir / "faceless.avi";
    cv::VideoWriter writer(f.faceless.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(160, 120));
    for (int i = 0; i < 10; ++i) {
      cv::Mat frame(120, 160, CV_8UC3, cv::Scalar(70, 90, 110));
      cv::rectangle(frame, cv::Rect(10 + 3 * i, 30, 30, 40), cv::Scalar(90, 90, 90), cv::FILLED);
      writer.write(frame);
    }
    return f;
  }();
  return files;
}

std::string Track(const std::filesystem::path& input, const std::string& out_name, const std::string& extra) {
  const Files& f = SharedFiles();
  return fmt::format("track {} --model {} --tracker {} --out {} --quiet {}", input.string(), f.model.string(),
                     f.tracker.string(), (f.dir / out_name).string(), extra);
}

nlohmann::json SummaryOf(const std::string& out_name) {
  std::ifstream in(SharedFiles().dir / out_name / "summary.json");
  return nlohmann::json::parse(in);
}

TEST(TrackStreams, EveryTrackedFrameArrivesWellFormed) {
  const Files& f = SharedFiles();
  UdpTestReceiver vmc, ifacialmocap;
  const CliResult run = RunGombf(Track(f.faces, "faces_out",
                                       fmt::format("--init-from-annotations --vmc {} --ifacialmocap {}",
                                                   vmc.destination(), ifacialmocap.destination())));
  ASSERT_EQ(run.status, 0) << run.output;
  const nlohmann::json summary = SummaryOf("faces_out");
  const int64_t tracked = summary["tracked"].get<int64_t>();
  EXPECT_GE(tracked, 1);

  std::vector<std::string> addresses;
  int64_t tracked_frames = 0, lost_frames = 0;
  for (const auto& datagram : vmc.ReceiveAll()) {
    EXPECT_LE(datagram.size(), 1472u);
    for (const auto& message : DecodeOscBundle(datagram).messages) {
      addresses.push_back(message.address);
      if (message.address == "/VMC/Ext/Blend/Val") {
        EXPECT_GE(message.FloatAt(1), 0.0f);
        EXPECT_LE(message.FloatAt(1), 1.0f);
      }
      if (message.address == "/VMC/Ext/OK") (message.IntAt(0) == 1 ? tracked_frames : lost_frames) += 1;
    }
  }
  EXPECT_EQ(tracked_frames, tracked);
  EXPECT_EQ(tracked_frames + lost_frames, 12);
  EXPECT_EQ(static_cast<int64_t>(addresses.size()), 57 * tracked_frames + 2 * lost_frames);
  EXPECT_EQ(addresses.front(), "/VMC/Ext/Blend/Val");
  EXPECT_EQ(addresses.back(), "/VMC/Ext/T");

  const auto texts = ifacialmocap.ReceiveAll();
  EXPECT_EQ(static_cast<int64_t>(texts.size()), tracked);
  for (const auto& text : texts) {
    const std::string s(text.begin(), text.end());
    EXPECT_EQ(std::count(s.begin(), s.end(), '='), 1) << s;
    EXPECT_NE(s.find("|=head#"), std::string::npos) << s;
  }
  ASSERT_EQ(summary["streams"].size(), 2u);
  EXPECT_EQ(summary["streams"][0]["protocol"], "vmc");
  EXPECT_EQ(summary["streams"][0]["tracked_frames"], tracked);
  EXPECT_EQ(summary["streams"][0]["send_errors"], 0);
  EXPECT_EQ(summary["streams"][1]["protocol"], "ifacialmocap");
  EXPECT_EQ(summary["streams"][1]["tracked_frames"], tracked);
}

TEST(TrackStreams, FramesWithoutAFaceSendOnlyOkZeroAndTheTime) {
  const Files& f = SharedFiles();
  UdpTestReceiver vmc, ifacialmocap;
  const CliResult run =
      RunGombf(Track(f.faceless, "faceless_out",
                     fmt::format("--vmc {} --ifacialmocap {}", vmc.destination(), ifacialmocap.destination())));
  EXPECT_EQ(run.status, 3) << run.output;  // no face in any frame
  const auto datagrams = vmc.ReceiveAll();
  ASSERT_EQ(datagrams.size(), 10u);
  for (size_t i = 0; i < datagrams.size(); ++i) {
    EXPECT_EQ(datagrams[i].size(), 64u);
    const auto messages = DecodeOscBundle(datagrams[i]).messages;
    ASSERT_EQ(messages.size(), 2u);
    EXPECT_EQ(messages[0].address, "/VMC/Ext/OK");
    EXPECT_EQ(messages[0].IntAt(0), 0);
    EXPECT_EQ(messages[1].address, "/VMC/Ext/T");
    EXPECT_NEAR(messages[1].FloatAt(0), 0.04 * static_cast<double>(i), 1e-4);
  }
  EXPECT_TRUE(ifacialmocap.ReceiveAll(50, 300).empty());
  EXPECT_EQ(SummaryOf("faceless_out")["streams"][0]["lost_frames"], 10);
}

TEST(TrackStreams, BadDestinationsAreRefusedByName) {
  const Files& f = SharedFiles();
  const CliResult port = RunGombf(Track(f.faceless, "bad_port_out", "--vmc 127.0.0.1:99999"));
  EXPECT_EQ(port.status, 105) << port.output;  // refused while parsing, like a numeric range
  EXPECT_NE(port.output.find("--vmc: '127.0.0.1:99999' is not HOST[:PORT] (port 99999 is not in [1, 65535])"),
            std::string::npos)
      << port.output;
  const CliResult bracket = RunGombf(Track(f.faceless, "bad_bracket_out", "--ifacialmocap '[::1'"));
  EXPECT_EQ(bracket.status, 105) << bracket.output;
  EXPECT_NE(bracket.output.find("is not HOST[:PORT] (no ']' after the IPv6 address)"), std::string::npos)
      << bracket.output;
  // A host that does not resolve fails before anything is read: here not even the model exists.
  const CliResult host =
      RunGombf(fmt::format("track {} --model {} --tracker {} --out {} --vmc no-such-host.invalid", f.faceless.string(),
                           (f.dir / "absent.gfm").string(), f.tracker.string(), (f.dir / "bad_host_out").string()));
  EXPECT_EQ(host.status, 1) << host.output;
  EXPECT_NE(host.output.find("--vmc: cannot resolve host 'no-such-host.invalid'"), std::string::npos) << host.output;
  EXPECT_FALSE(std::filesystem::exists(f.dir / "bad_host_out" / "tracking.csv"));
  // A model whose expressions are not ICT's cannot speak ARKit names: refused by name, nothing tracked.
  const auto other_model = f.dir / "procedural.gfm";
  WriteFaceModel(other_model, testing::ProceduralFaceModel());
  const auto other_tracker = f.dir / "procedural.gmbf";
  WriteTrackerFile(other_tracker, testing::TrainTinyProceduralTracker(testing::ProceduralFaceModel(), 30, 2));
  UdpTestReceiver receiver;
  const CliResult names = RunGombf(fmt::format("track {} --model {} --tracker {} --out {} --quiet --vmc {}",
                                               f.faceless.string(), other_model.string(), other_tracker.string(),
                                               (f.dir / "bad_names_out").string(), receiver.destination()));
  EXPECT_EQ(names.status, 1) << names.output;
  EXPECT_NE(names.output.find("--vmc: the face model's expressions cannot be streamed as ARKit blendshapes: "),
            std::string::npos)
      << names.output;
  EXPECT_NE(names.output.find("not an ARKit source: mouthSmile, browRaise, eyeBlink"), std::string::npos)
      << names.output;
  EXPECT_TRUE(receiver.ReceiveAll(50, 300).empty());
}

}  // namespace
}  // namespace gombf
