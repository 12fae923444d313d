#include "gombf/synthesis/scene_prior.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "gombf/core/error.h"
#include "gombf/io/image_io.h"
#include "gombf/render/scene_spec.h"

namespace gombf {

namespace {

double SymmetricAngle(Rng& rng, double max_degrees) {
  // Half of the draws from the central half of the range: small angles are more common in real data.
  const double range = UniformDouble(rng) < 0.5 ? 0.5 * max_degrees : max_degrees;
  return Radians(UniformDouble(rng, -range, range));
}

// Expression "actions": a symmetric pair moves together more often than not.
struct Action {
  std::vector<int> indices;
};

std::vector<Action> ExpressionActions(const FaceModel& model) {
  std::vector<Action> actions;
  std::vector<bool> used(model.num_expressions(), false);
  for (int j = 0; j < model.num_expressions(); ++j) {
    if (used[j]) continue;
    const std::string& name = model.expression_names[j];
    used[j] = true;
    Action action{{j}};
    if (name.size() > 2 && name.substr(name.size() - 2) == "_L") {
      const int partner = model.ExpressionIndex(name.substr(0, name.size() - 2) + "_R");
      if (partner >= 0) {
        used[partner] = true;
        actions.push_back({{j}});
        actions.push_back({{partner}});
        action.indices.push_back(partner);
        actions.push_back(action);  // the pair together: twice as likely as either side alone
      }
    }
    actions.push_back(action);
  }
  return actions;
}

}  // namespace

EulerAngles SamplePose(Rng& rng, const PosePrior& prior) {
  EulerAngles pose;
  pose.yaw = SymmetricAngle(rng, prior.max_yaw_degrees);
  pose.pitch = SymmetricAngle(rng, prior.max_pitch_degrees);
  pose.roll = SymmetricAngle(rng, prior.max_roll_degrees);
  return pose;
}

Eigen::VectorXf SampleExpression(Rng& rng, const FaceModel& model, double neutral_probability) {
  Eigen::VectorXf expression = Eigen::VectorXf::Zero(model.num_expressions());
  if (UniformDouble(rng) < neutral_probability) return expression;
  static thread_local const FaceModel* cached_model = nullptr;
  static thread_local std::vector<Action> actions;
  if (cached_model != &model) {
    actions = ExpressionActions(model);
    cached_model = &model;
  }
  if (actions.empty()) return expression;
  const int count = UniformInt(rng, 1, 4);
  for (int k = 0; k < count; ++k) {
    const Action& action = actions[UniformInt(rng, 0, static_cast<int>(actions.size()) - 1)];
    const float weight = static_cast<float>(UniformDouble(rng, 0.2, 1.0));
    for (const int j : action.indices) expression[j] = std::max(expression[j], weight);
  }
  // Blinks and eye-look shapes conflict with wide eyes; keep the combination plausible.
  for (const char* side : {"_L", "_R"}) {
    const int blink = model.ExpressionIndex(std::string("eyeBlink") + side);
    const int wide = model.ExpressionIndex(std::string("eyeWide") + side);
    if (blink >= 0 && wide >= 0 && expression[blink] > 0 && expression[wide] > 0) expression[wide] = 0;
  }
  return expression;
}

Eigen::Vector3d SampleTranslation(Rng& rng, const FaceModel& model, const Eigen::Matrix3d& R_cam_from_model,
                                  const PinholeCamera& camera, const PosePrior& prior) {
  const double span = UniformDouble(rng, prior.min_face_span, prior.max_face_span);
  const double distance = DistanceForFaceSpan(model, camera, span);
  Eigen::Vector3d t = TranslationForDistance(model, R_cam_from_model, distance);
  // Shift the face centre in the image by up to ±max_centre_offset of the image size.
  const double dx = UniformDouble(rng, -prior.max_centre_offset, prior.max_centre_offset) * camera.width;
  const double dy = UniformDouble(rng, -prior.max_centre_offset, prior.max_centre_offset) * camera.height;
  t.x() += dx * distance / camera.focal_length_px;
  t.y() += dy * distance / camera.focal_length_px;
  return t;
}

std::vector<PhongLight> PhongLightTable(uint64_t seed) {
  std::vector<PhongLight> table;
  const double azimuths[] = {-60, -35, -12, 12, 35, 60};
  const double elevations[] = {-20, 15, 45};
  int index = 0;
  for (const double elevation : elevations)
    for (const double azimuth : azimuths)
      for (int variant = 0; variant < 4; ++variant, ++index) {
        Rng rng(SeedForItem(seed, 0x9a0e, index));
        const double az = Radians(azimuth + UniformDouble(rng, -6, 6)),
                     el = Radians(elevation + UniformDouble(rng, -6, 6));
        PhongLight light;
        light.direction_to_light = Eigen::Vector3f(float(std::sin(az) * std::cos(el)), float(-std::sin(el)),
                                                   float(-std::cos(az) * std::cos(el)))
                                       .normalized();
        light.ambient = float(UniformDouble(rng, 0.15, 0.45));
        light.diffuse = float(UniformDouble(rng, 0.5, 0.9));
        light.specular = float(UniformDouble(rng, 0.0, 0.35));
        light.shininess = float(UniformDouble(rng, 5, 50));
        const float warmth = float(UniformDouble(rng, -0.08, 0.08));
        light.color = Eigen::Vector3f(1.0f + warmth, 1.0f, 1.0f - warmth) * float(UniformDouble(rng, 0.9, 1.15));
        table.push_back(light);
      }
  return table;
}

void NormaliseShExposure(SphericalHarmonicsLight& light, float level) {
  const float front = light.Irradiance({0, 0, -1}).mean();
  if (front > 1e-6f) light.radiance *= level * 3.14159265f / front;
}

SphericalHarmonicsLight SampleShLighting(Rng& rng) {
  // A small float panorama: sky above, ground below, and one or two soft bright lobes.
  constexpr int W = 64, H = 32;
  cv::Mat environment(H, W, CV_32FC3);
  const Eigen::Vector3f sky(float(UniformDouble(rng, 0.5, 1.0)), float(UniformDouble(rng, 0.5, 1.0)),
                            float(UniformDouble(rng, 0.6, 1.1)));
  const Eigen::Vector3f ground = Eigen::Vector3f(
      float(UniformDouble(rng, 0.1, 0.4)), float(UniformDouble(rng, 0.1, 0.35)), float(UniformDouble(rng, 0.08, 0.3)));
  const int lobes = UniformInt(rng, 1, 2);
  std::vector<Eigen::Vector3f> lobe_direction, lobe_color;
  std::vector<float> lobe_width;
  for (int k = 0; k < lobes; ++k) {
    const double longitude = Radians(UniformDouble(rng, -100, 100));
    const double polar = Radians(UniformDouble(rng, 30, 110));
    lobe_direction.emplace_back(float(std::sin(polar) * std::sin(longitude)), float(-std::cos(polar)),
                                float(-std::sin(polar) * std::cos(longitude)));
    const float warmth = float(UniformDouble(rng, -0.25, 0.25));
    lobe_color.push_back(Eigen::Vector3f(1.0f + warmth, 1.0f, 1.0f - warmth) *
                         float(UniformDouble(rng, 4, 14) / (k + 1)));
    lobe_width.push_back(float(UniformDouble(rng, 0.15, 0.4)));
  }
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3f d = EquirectangularDirection(u, v, W, H);
      const float up = 0.5f * (1.0f - d.y());
      Eigen::Vector3f radiance = ground + up * (sky - ground);
      for (int k = 0; k < lobes; ++k) {
        const float angle = std::acos(std::clamp(d.dot(lobe_direction[k]), -1.0f, 1.0f));
        radiance += lobe_color[k] * std::exp(-angle * angle / (2 * lobe_width[k] * lobe_width[k]));
      }
      environment.at<cv::Vec3f>(v, u) = cv::Vec3f(radiance.z(), radiance.y(), radiance.x());
    }
  SphericalHarmonicsLight light = ProjectEnvironmentToSh(environment, 1.0f, "lighting prior");
  NormaliseShExposure(light, float(UniformDouble(rng, 0.75, 1.1)));
  light.specular = float(UniformDouble(rng, 0.0, 0.2));
  light.shininess = float(UniformDouble(rng, 8, 40));
  return light;
}

SphericalHarmonicsLight ShFromEnvironment(Rng& rng, const cv::Mat& environment, const std::string& name) {
  GOMBF_CHECK(!environment.empty(), "{}: empty environment image", name);
  // Rotate about the vertical axis: a horizontal roll of the panorama; mirror half the time.
  cv::Mat rotated;
  const int shift = UniformInt(rng, 0, environment.cols - 1);
  if (shift == 0)
    rotated = environment.clone();
  else
    cv::hconcat(environment.colRange(shift, environment.cols), environment.colRange(0, shift), rotated);
  if (UniformDouble(rng) < 0.5) cv::flip(rotated, rotated, 1);
  SphericalHarmonicsLight light = ProjectEnvironmentToSh(rotated, 1.0f, name);
  NormaliseShExposure(light, float(UniformDouble(rng, 0.75, 1.1)));
  light.specular = float(UniformDouble(rng, 0.0, 0.15));
  return light;
}

cv::Mat NoiseBackground(Rng& rng, int width, int height) {
  cv::Mat background(height, width, CV_8UC3);
  const cv::Scalar mean(UniformDouble(rng, 25, 230), UniformDouble(rng, 25, 230), UniformDouble(rng, 25, 230));
  const double sigma = UniformDouble(rng, 10, 45);
  cv::RNG cv_rng(rng());
  cv_rng.fill(background, cv::RNG::NORMAL, mean, cv::Scalar::all(sigma));
  cv::GaussianBlur(background, background, cv::Size(3, 3), UniformDouble(rng, 0.3, 1.0));
  return background;
}

cv::Mat ProceduralBackground(Rng& rng, int width, int height) {
  cv::Mat image(height, width, CV_32FC3);
  const cv::Vec3f a(float(UniformDouble(rng, 0.1, 0.9)), float(UniformDouble(rng, 0.1, 0.9)),
                    float(UniformDouble(rng, 0.1, 0.9)));
  const cv::Vec3f b(float(UniformDouble(rng, 0.05, 0.8)), float(UniformDouble(rng, 0.05, 0.8)),
                    float(UniformDouble(rng, 0.05, 0.8)));
  const double angle = UniformDouble(rng, 0, 2 * M_PI);
  const float gx = float(std::cos(angle)), gy = float(std::sin(angle));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const float t =
          std::clamp(0.5f + (gx * (x - width / 2.0f) + gy * (y - height / 2.0f)) / float(width + height), 0.0f, 1.0f);
      image.at<cv::Vec3f>(y, x) = a + t * (b - a);
    }
  cv::RNG cv_rng(rng());
  // Blurred multi-scale noise and a few soft rectangles (shelves, windows, doors).
  for (int scale : {4, 12, 40}) {
    cv::Mat noise(std::max(2, height / scale), std::max(2, width / scale), CV_32FC3);
    cv_rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(0.06));
    cv::resize(noise, noise, image.size(), 0, 0, cv::INTER_CUBIC);
    image += noise;
  }
  const int rectangles = UniformInt(rng, 2, 6);
  for (int k = 0; k < rectangles; ++k) {
    const int w = UniformInt(rng, width / 10, width / 2), h = UniformInt(rng, height / 10, height / 2);
    const cv::Rect rect(UniformInt(rng, -w / 2, width - w / 2), UniformInt(rng, -h / 2, height - h / 2), w, h);
    const cv::Scalar color(UniformDouble(rng, 0.05, 0.95), UniformDouble(rng, 0.05, 0.95),
                           UniformDouble(rng, 0.05, 0.95));
    cv::Mat layer = image.clone();
    cv::rectangle(layer, rect, color, cv::FILLED);
    cv::addWeighted(image, 0.4, layer, 0.6, 0, image);
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), UniformDouble(rng, 1.0, 4.0));
  cv::Mat out;
  image.convertTo(out, CV_8UC3, 255.0);
  return out;
}

cv::Mat RandomCrop(Rng& rng, const cv::Mat& photo, int width, int height) {
  GOMBF_CHECK(!photo.empty(), "background: empty photo");
  const double aspect = double(width) / height;
  const double scale = UniformDouble(rng, 0.3, 1.0);
  int crop_w = int(std::min<double>(photo.cols, photo.rows * aspect) * scale);
  int crop_h = int(crop_w / aspect);
  crop_w = std::clamp(crop_w, 1, photo.cols);
  crop_h = std::clamp(crop_h, 1, photo.rows);
  const int x = UniformInt(rng, 0, photo.cols - crop_w), y = UniformInt(rng, 0, photo.rows - crop_h);
  cv::Mat crop;
  cv::resize(photo(cv::Rect(x, y, crop_w, crop_h)), crop, cv::Size(width, height), 0, 0,
             crop_w > width ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (UniformDouble(rng) < 0.5) cv::flip(crop, crop, 1);
  if (crop.channels() == 1) cv::cvtColor(crop, crop, cv::COLOR_GRAY2BGR);
  return crop;
}

std::vector<std::filesystem::path> ListImages(const std::filesystem::path& folder, const std::string& what) {
  GOMBF_CHECK(std::filesystem::is_directory(folder), "{}: '{}' is not a folder", what, folder.string());
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(folder))
    if (entry.is_regular_file() && HasImageExtension(entry.path())) images.push_back(entry.path());
  std::sort(images.begin(), images.end());
  GOMBF_CHECK(!images.empty(), "{}: no images (.jpg, .png, .bmp) in '{}'", what, folder.string());
  return images;
}

}  // namespace gombf
