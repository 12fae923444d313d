#include "testing/procedural_faces.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "gombf/core/error.h"
#include "gombf/core/random.h"
#include "gombf/geometry/camera.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/projection/face_projection.h"

namespace gombf::testing {

namespace {

// The 68 landmarks of the neutral face, model frame (x to the subject's left, y up, z toward the
// viewer), centimetres.
std::array<Eigen::Vector3f, kNumLandmarks> NeutralLandmarks() {
  std::array<Eigen::Vector3f, kNumLandmarks> p;
  for (int i = 0; i <= 16; ++i) {
    const float a = static_cast<float>(M_PI) * i / 16.f;
    p[i] = {-7.f * std::cos(a), 1.5f - 7.5f * std::sin(a), -4.f + 4.f * std::sin(a)};
  }
  for (int k = 0; k < 5; ++k) {
    const float lift = 0.4f * std::sin(static_cast<float>(M_PI) * k / 4.f);
    p[17 + k] = {-6.f + 1.1f * k, 4.2f + lift, 0.6f + 0.2f * k};
    p[26 - k] = {6.f - 1.1f * k, 4.2f + lift, 0.6f + 0.2f * k};
  }
  for (int k = 0; k < 4; ++k) p[27 + k] = {0.f, 3.2f - 1.f * k, 1.5f + 0.7f * k};
  const float nostril_x[5] = {-1.4f, -0.7f, 0.f, 0.7f, 1.4f}, nostril_y[5] = {-0.6f, -0.8f, -0.9f, -0.8f, -0.6f},
              nostril_z[5] = {2.0f, 2.4f, 2.7f, 2.4f, 2.0f};
  for (int k = 0; k < 5; ++k) p[31 + k] = {nostril_x[k], nostril_y[k], nostril_z[k]};
  const float eye_dx[6] = {-1.25f, -0.45f, 0.45f, 1.25f, 0.45f, -0.45f},
              eye_dy[6] = {0.f, 0.5f, 0.5f, 0.f, -0.45f, -0.45f};
  for (int k = 0; k < 6; ++k) {
    p[36 + k] = {-3.2f + eye_dx[k], 2.4f + eye_dy[k], 1.0f};
    p[42 + k] = {3.2f + eye_dx[k], 2.4f + eye_dy[k], 1.0f};
  }
  const float outer_x[12] = {-2.4f, -1.6f, -0.7f, 0.f, 0.7f, 1.6f, 2.4f, 1.6f, 0.7f, 0.f, -0.7f, -1.6f};
  const float outer_y[12] = {0.f, 0.6f, 0.9f, 0.8f, 0.9f, 0.6f, 0.f, -0.7f, -1.0f, -1.05f, -1.0f, -0.7f};
  for (int k = 0; k < 12; ++k) p[48 + k] = {outer_x[k], -3.3f + outer_y[k], 2.0f - 0.3f * std::abs(outer_x[k])};
  const float inner_x[8] = {-1.9f, -0.8f, 0.f, 0.8f, 1.9f, 0.8f, 0.f, -0.8f};
  const float inner_y[8] = {0.f, 0.3f, 0.3f, 0.3f, 0.f, -0.3f, -0.3f, -0.3f};
  for (int k = 0; k < 8; ++k) p[60 + k] = {inner_x[k], -3.3f + inner_y[k], 1.9f - 0.3f * std::abs(inner_x[k])};
  return p;
}

// How an expression moves landmark i at full weight (cm).
Eigen::Vector3f ExpressionDelta(int expression, int i) {
  Eigen::Vector3f d = Eigen::Vector3f::Zero();
  switch (expression) {
    case 0:  // jawOpen
      if (i >= 4 && i <= 12) d.y() = -1.5f * (1.f - std::abs(i - 8) / 5.f);
      if (i >= 55 && i <= 59) d.y() = -1.6f;
      if (i >= 65 && i <= 67) d.y() = -1.5f;
      if (i == 48 || i == 54 || i == 60 || i == 64) d.y() = -0.6f;
      break;
    case 1:  // mouthSmile
      if (i == 48 || i == 60) d = {-0.5f, 0.5f, -0.2f};
      if (i == 54 || i == 64) d = {0.5f, 0.5f, -0.2f};
      if (i == 49 || i == 53 || i == 55 || i == 59) d.y() = 0.25f;
      break;
    case 2:  // browRaise
      if (i >= 17 && i <= 26) d.y() = 0.8f;
      break;
    case 3:  // eyeBlink
      if (i == 37 || i == 38 || i == 43 || i == 44) d.y() = -0.45f;
      if (i == 40 || i == 41 || i == 46 || i == 47) d.y() = 0.1f;
      break;
  }
  return d;
}

constexpr int kExpressions = 4;

std::vector<cv::Point> Scaled(const Landmarks2D& l, std::initializer_list<int> indices, int shift) {
  std::vector<cv::Point> points;
  const double scale = 1 << shift;
  for (int i : indices) points.emplace_back(cvRound(l(0, i) * scale), cvRound(l(1, i) * scale));
  return points;
}

}  // namespace

FaceModel ProceduralFaceModel() {
  FaceModel model;
  const auto neutral = NeutralLandmarks();
  // Vertices: the 68 landmarks, then two contour candidates per non-chin jaw landmark, each further
  // in and further forward on the cheek.
  std::vector<Eigen::Vector3f> vertices(neutral.begin(), neutral.end());
  std::vector<int> source_landmark(kNumLandmarks);
  for (int i = 0; i < kNumLandmarks; ++i) source_landmark[i] = i;
  for (int j = 0; j < kNumJawLandmarks; ++j) {
    ContourLine line;
    line.landmark = j;
    line.vertex_ids.push_back(j);
    if (j != kChin) {
      for (int k = 1; k <= 2; ++k) {
        const Eigen::Vector3f& p = neutral[j];
        line.vertex_ids.push_back(static_cast<int>(vertices.size()));
        vertices.push_back({p.x() * (1.f - 0.2f * k), p.y(), p.z() + 1.1f * k});
        source_landmark.push_back(j);
      }
    }
    model.contour_lines.push_back(line);
  }
  const int V = static_cast<int>(vertices.size());
  model.neutral_vertices.resize(3, V);
  for (int v = 0; v < V; ++v) model.neutral_vertices.col(v) = vertices[v];
  model.identity_basis.setZero(3 * V, 2);
  model.expression_basis.setZero(3 * V, kExpressions);
  for (int v = 0; v < V; ++v) {
    model.identity_basis(3 * v + 0, 0) = 0.08f * vertices[v].x();  // wider face
    model.identity_basis(3 * v + 1, 1) = 0.08f * vertices[v].y();  // longer face
    for (int e = 0; e < kExpressions; ++e)
      model.expression_basis.block<3, 1>(3 * v, e) = ExpressionDelta(e, source_landmark[v]);
  }
  model.identity_stddev = Eigen::VectorXf::Ones(2);
  model.expression_names = {"jawOpen", "mouthSmile", "browRaise", "eyeBlink"};
  for (int i = 0; i < kNumLandmarks; ++i) model.landmark_vertex_ids[i] = i;
  model.parts.push_back(MeshPart{"face", 0, V});
  model.source_description = "procedural stand-in face model (testing/procedural_faces.h)";
  model.Validate();
  return model;
}

cv::Mat DrawProceduralFace(const Landmarks2D& l, int width, int height, uint64_t seed) {
  GOMBF_CHECK(width > 0 && height > 0, "procedural face: image size {}x{}", width, height);
  Rng rng(seed);
  cv::Mat image(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      image.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(110 + 35 * StandardNormal(rng));
  cv::GaussianBlur(image, image, cv::Size(0, 0), 2.0);
  constexpr int kShift = 4;
  const auto fill = [&](std::initializer_list<int> indices, int value) {
    std::vector<std::vector<cv::Point>> polygon{Scaled(l, indices, kShift)};
    cv::fillPoly(image, polygon, cv::Scalar(value), cv::LINE_AA, kShift);
  };
  const auto line = [&](std::initializer_list<int> indices, int value, int thickness) {
    std::vector<std::vector<cv::Point>> polyline{Scaled(l, indices, kShift)};
    cv::polylines(image, polyline, false, cv::Scalar(value), thickness, cv::LINE_AA, kShift);
  };
  fill({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17}, 175);
  fill({36, 37, 38, 39, 40, 41}, 45);
  fill({42, 43, 44, 45, 46, 47}, 45);
  line({17, 18, 19, 20, 21}, 70, 2);
  line({22, 23, 24, 25, 26}, 70, 2);
  line({27, 28, 29, 30}, 120, 1);
  line({31, 32, 33, 34, 35}, 80, 2);
  fill({48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59}, 105);
  fill({60, 61, 62, 63, 64, 65, 66, 67}, 25);
  line({0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16}, 95, 2);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  return image;
}

ProceduralSet MakeProceduralSet(const FaceModel& model, int count, uint64_t seed, int width, int height,
                                const std::string& source) {
  GOMBF_CHECK(count > 0, "procedural set: {} samples", count);
  const LandmarkBasis basis(model);
  const PinholeCamera camera = PinholeCamera::Default(width, height);
  ProceduralSet result;
  result.set.model_fingerprint = model.Fingerprint();
  result.set.expression_names = model.expression_names;
  for (int i = 0; i < count; ++i) {
    Rng rng(SeedForItem(seed, 0x9f0c, i));
    TrainingSample sample;
    sample.identity.resize(model.num_identities());
    for (int k = 0; k < model.num_identities(); ++k) sample.identity[k] = 0.7 * StandardNormal(rng);
    sample.expression.resize(model.num_expressions());
    for (int k = 0; k < model.num_expressions(); ++k)
      sample.expression[k] = UniformDouble(rng) < 0.5 ? UniformDouble(rng) : 0.0;
    sample.rotation = {Radians(UniformDouble(rng, -20, 20)), Radians(UniformDouble(rng, -10, 10)),
                       Radians(UniformDouble(rng, -10, 10))};
    sample.translation_cm = {UniformDouble(rng, -1.5, 1.5), UniformDouble(rng, -1.5, 1.5), UniformDouble(rng, 50, 60)};
    for (int k = 0; k < kNumLandmarks; ++k)
      for (int c = 0; c < 2; ++c) sample.displacement_px(c, k) = 0.4 * StandardNormal(rng);
    sample.camera = camera;
    MotionVector motion(model.num_expressions());
    motion.expression() = sample.expression;
    motion.rotation() = sample.rotation.AsVector();
    motion.translation_cm() = sample.translation_cm;
    motion.displacement_px() = sample.displacement_px;
    const PersonalizedLandmarkBasis personal(basis, sample.identity);
    LandmarkSelection selection{};
    sample.landmarks_px = ProjectLandmarks(personal, motion, camera, &selection, true);
    sample.source = source;
    sample.pixel_origin = 0;  // the renderer's 0-based pixel centres
    sample.image = fmt::format("{}_{:05d}.png", source, i);
    result.grey.push_back(DrawProceduralFace(sample.landmarks_px, width, height, SeedForItem(seed, 0x9f0d, i)));
    result.set.samples.push_back(std::move(sample));
  }
  return result;
}

std::filesystem::path WriteProceduralSet(ProceduralSet& set, const std::filesystem::path& folder,
                                         const std::string& name) {
  std::filesystem::create_directories(folder);
  for (size_t i = 0; i < set.set.samples.size(); ++i) {
    auto& sample = set.set.samples[i];
    sample.image = std::filesystem::absolute(folder / sample.image.filename());
    GOMBF_CHECK(cv::imwrite(sample.image.string(), set.grey[i]), "procedural set: cannot write {}",
                sample.image.string());
  }
  const auto path = folder / (name + ".gds");
  WriteTrainingSet(path, set.set);
  return path;
}

}  // namespace gombf::testing
