#include "gombf/tracking/neutral_calibration.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"

namespace gombf {

namespace {
constexpr const char* kFormatName = "gombf-neutral-face";
}

void NeutralFace::Validate(std::string_view context) const {
  GOMBF_CHECK(frames >= 1, "{}: frames must be at least 1, got {}", context, frames);
  GOMBF_CHECK(!expression_names.empty(), "{}: no expression names", context);
  GOMBF_CHECK(weights.size() == static_cast<Eigen::Index>(expression_names.size()),
              "{}: {} neutral weights for {} expression names", context, weights.size(), expression_names.size());
  std::set<std::string> seen;
  for (size_t j = 0; j < expression_names.size(); ++j) {
    GOMBF_CHECK(!expression_names[j].empty(), "{}: expression_names[{}] is empty", context, j);
    GOMBF_CHECK(seen.insert(expression_names[j]).second, "{}: expression name '{}' appears twice", context,
                expression_names[j]);
    const double w = weights[static_cast<Eigen::Index>(j)];
    GOMBF_CHECK(std::isfinite(w) && w >= 0 && w <= kMaxNeutralWeight, "{}: neutral[{}] ({}) = {} is not in [0, {}]",
                context, j, expression_names[j], w, kMaxNeutralWeight);
  }
}

void NeutralFace::CheckNames(const std::vector<std::string>& names, std::string_view context) const {
  GOMBF_CHECK(names.size() == expression_names.size(),
              "{}: the rest face has {} expressions, the model {} (recorded with another model?)", context,
              expression_names.size(), names.size());
  for (size_t j = 0; j < names.size(); ++j)
    GOMBF_CHECK(names[j] == expression_names[j],
                "{}: expression {} is '{}' in the rest face but '{}' in the model (recorded with another model?)",
                context, j, expression_names[j], names[j]);
}

Eigen::VectorXd ExpressionRelativeToNeutral(const Eigen::VectorXd& weights, const Eigen::VectorXd& neutral) {
  GOMBF_CHECK(weights.size() == neutral.size(), "neutral calibration: {} weights for a rest face of {}", weights.size(),
              neutral.size());
  Eigen::VectorXd out(weights.size());
  for (Eigen::Index j = 0; j < weights.size(); ++j) {
    const double n = std::clamp(neutral[j], 0.0, kMaxNeutralWeight);
    out[j] = std::clamp((weights[j] - n) / (1.0 - n), 0.0, 1.0);
  }
  return out;
}

NeutralCalibration::NeutralCalibration(std::vector<std::string> expression_names, int frames_to_record)
    : expression_names_(std::move(expression_names)), frames_to_record_(frames_to_record) {
  GOMBF_CHECK(frames_to_record >= 1, "neutral calibration: frames to record must be at least 1, got {}",
              frames_to_record);
  GOMBF_CHECK(!expression_names_.empty(), "neutral calibration: no expression names");
  sum_ = Eigen::VectorXd::Zero(expression_names_.size());
  neutral_ = sum_;
}

NeutralCalibration::NeutralCalibration(NeutralFace neutral) {
  neutral.Validate("neutral calibration");
  expression_names_ = std::move(neutral.expression_names);
  frames_to_record_ = frames_recorded_ = neutral.frames;
  neutral_ = neutral.weights;
  sum_ = neutral_ * neutral.frames;
}

FrameResult NeutralCalibration::Apply(const FrameResult& result) {
  if (!result.success) return result;
  GOMBF_CHECK(result.motion.num_expressions() == static_cast<int>(expression_names_.size()),
              "neutral calibration: frame {} has {} expressions, the rest face {}", result.frame_number,
              result.motion.num_expressions(), expression_names_.size());
  if (recording()) {
    GOMBF_CHECK(result.motion.expression().allFinite(), "neutral calibration: frame {}: expression is not finite",
                result.frame_number);
    sum_ += result.motion.expression();
    ++frames_recorded_;
    neutral_ = (sum_ / frames_recorded_).cwiseMax(0.0).cwiseMin(kMaxNeutralWeight);
  }
  FrameResult out = result;
  out.motion.expression() = ExpressionRelativeToNeutral(result.motion.expression(), neutral_);
  return out;
}

NeutralFace NeutralCalibration::neutral() const {
  return {.expression_names = expression_names_, .weights = neutral_, .frames = frames_recorded_};
}

void WriteNeutralFaceFile(const std::filesystem::path& path, const NeutralFace& neutral) {
  neutral.Validate(path.string());
  nlohmann::json json = {
      {"format", kFormatName},
      {"version", kNeutralFileVersion},
      {"frames", neutral.frames},
      {"expression_names", neutral.expression_names},
      {"neutral", std::vector<double>(neutral.weights.data(), neutral.weights.data() + neutral.weights.size())}};
  WriteTextFileAtomically(path, json.dump(2) + "\n");
}

NeutralFace ReadNeutralFaceFile(const std::filesystem::path& path) {
  const std::string name = path.string();
  CheckReadableFile(path, "neutral face file");  // a directory, FIFO, device or unreadable file, by name
  std::ifstream in(path, std::ios::binary);
  GOMBF_CHECK(in.good(), "{}: cannot open the neutral face file", name);
  std::stringstream buffer;
  buffer << in.rdbuf();
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(buffer.str());
  } catch (const nlohmann::json::exception& e) {
    Fail("{}: not JSON ({})", name, e.what());
  }
  GOMBF_CHECK(json.is_object(), "{}: not a neutral face file (a JSON object with \"format\": \"{}\")", name,
              kFormatName);
  GOMBF_CHECK(json.contains("format") && json["format"].is_string() && json["format"] == kFormatName,
              "{}: \"format\" must be \"{}\" (not a neutral face file)", name, kFormatName);
  GOMBF_CHECK(json.contains("version") && json["version"].is_number_integer(),
              "{}: \"version\" is missing or not an integer", name);
  GOMBF_CHECK(json["version"].get<int64_t>() == kNeutralFileVersion,
              "{}: version {} is not supported (this gombf reads version {})", name, json["version"].get<int64_t>(),
              kNeutralFileVersion);
  GOMBF_CHECK(json.contains("frames") && json["frames"].is_number_integer(),
              "{}: \"frames\" is missing or not an integer", name);
  const int64_t frames = json["frames"].get<int64_t>();
  GOMBF_CHECK(frames >= 1 && frames <= 1000000000, "{}: \"frames\" = {} is not in [1, 1000000000]", name, frames);
  GOMBF_CHECK(json.contains("expression_names") && json["expression_names"].is_array(),
              "{}: \"expression_names\" is missing or not an array", name);
  GOMBF_CHECK(json.contains("neutral") && json["neutral"].is_array(), "{}: \"neutral\" is missing or not an array",
              name);
  NeutralFace neutral;
  neutral.frames = static_cast<int>(frames);
  const auto& names = json["expression_names"];
  for (size_t j = 0; j < names.size(); ++j) {
    GOMBF_CHECK(names[j].is_string(), "{}: expression_names[{}] is not a string", name, j);
    neutral.expression_names.push_back(names[j].get<std::string>());
  }
  const auto& weights = json["neutral"];
  neutral.weights.resize(static_cast<Eigen::Index>(weights.size()));
  for (size_t j = 0; j < weights.size(); ++j) {
    GOMBF_CHECK(weights[j].is_number(), "{}: neutral[{}] is not a number", name, j);
    neutral.weights[static_cast<Eigen::Index>(j)] = weights[j].get<double>();
  }
  neutral.Validate(name);
  return neutral;
}

}  // namespace gombf
