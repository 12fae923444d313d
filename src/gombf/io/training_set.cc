#include "gombf/io/training_set.h"

#include <cmath>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"
#include "gombf/core/value_ranges.h"
#include "gombf/io/detail/training_set_codec.h"

namespace gombf {

namespace {

// Section tags. HEAD: fingerprint, expression names, sample count, identity and expression sizes.
// SMPL: the samples, one fixed-order record each (see WriteSample).
constexpr char kHeadTag[] = "HEAD";
constexpr char kSamplesTag[] = "SMPL";

// How an image path is stored.
enum class PathKind : uint8_t { kEmpty = 0, kRelativeToFile = 1, kAbsolute = 2 };

std::filesystem::path Normalised(const std::filesystem::path& path) {
  return std::filesystem::absolute(path).lexically_normal();
}

// The folder-relative form when `image` lies below `folder`, else empty.
std::filesystem::path RelativeBelow(const std::filesystem::path& image, const std::filesystem::path& folder) {
  const auto relative = image.lexically_relative(folder);
  if (relative.empty() || relative.is_absolute()) return {};
  const auto first = *relative.begin();
  if (first == ".." || first == ".") return {};
  return relative;
}

void PutDoubles(ByteWriter& writer, const double* values, size_t count) {
  writer.PutArray(std::span<const double>(values, count));
}

template <typename Fixed>
Fixed GetFixed(ByteReader& reader, const std::string& name, size_t sample, const char* field) {
  const std::vector<double> values = reader.GetVector<double>();
  GOMBF_CHECK(values.size() == static_cast<size_t>(Fixed::SizeAtCompileTime),
              "{}: sample {}: {} has {} values, expected {}", name, sample, field, values.size(),
              Fixed::SizeAtCompileTime);
  return Eigen::Map<const Fixed>(values.data());
}

Eigen::VectorXd GetDynamic(ByteReader& reader) {
  const std::vector<double> values = reader.GetVector<double>();
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

}  // namespace

namespace detail {

void ValidateTrainingSet(const TrainingSet& set, const std::string& name) {
  const size_t expression_dim = set.expression_names.size();
  const Eigen::Index identity_dim = set.samples.empty() ? 0 : set.samples.front().identity.size();
  for (size_t i = 0; i < set.samples.size(); ++i) {
    const TrainingSample& s = set.samples[i];
    const std::string where = fmt::format("{}: sample {}", name, i);
    // Every field against its range (core/value_ranges.h, the rules of the matching options):
    // "x.gds: sample 2: focal_length_px = -5 is not in [1, 100000]".
    const auto check_in = [&](double value, const char* field, long index, const ValueRange& range) {
      GOMBF_CHECK(range.Contains(value), "{}", OutOfRangeMessage(where, field, index, value, range));
    };
    const auto check_all_in = [&](const double* values, Eigen::Index count, const char* field,
                                  const ValueRange& range) {
      for (Eigen::Index k = 0; k < count; ++k) check_in(values[k], field, static_cast<long>(k), range);
    };
    GOMBF_CHECK(s.identity.size() == identity_dim, "{}: identity has {} coefficients but sample 0 has {}", where,
                s.identity.size(), identity_dim);
    GOMBF_CHECK(static_cast<size_t>(s.expression.size()) == expression_dim,
                "{}: expression has {} coefficients but the set names {} expressions", where, s.expression.size(),
                expression_dim);
    check_in(s.camera.width, "width", -1, kImageSidePxRange);
    check_in(s.camera.height, "height", -1, kImageSidePxRange);
    check_in(s.camera.focal_length_px, "focal_length_px", -1, kFocalLengthPxRange);
    // The principal point lies inside the image (as --principal-point must); one pixel of slack for the
    // 1-based pixel origin of .pts labels.
    check_in(s.camera.cx, "cx", -1, {-1, s.camera.width + 1.0});
    check_in(s.camera.cy, "cy", -1, {-1, s.camera.height + 1.0});
    // α is in the model's units and the reader does not know the model: it refuses what is absurd for any
    // model; the trainer checks every α_i against its model's own 10 σ_i (CheckIdentityWithinModel).
    check_all_in(s.identity.data(), s.identity.size(), "identity", kIdentityCoefficientRange);
    check_all_in(s.expression.data(), s.expression.size(), "expression", kExpressionWeightRange);
    const Eigen::Vector3d rotation = s.rotation.AsVector();
    check_all_in(rotation.data(), 3, "rotation", kEulerAngleRadRange);
    check_all_in(s.translation_cm.data(), 3, "translation_cm", kTranslationCmRange);
    // The face is in front of the camera.
    GOMBF_CHECK(s.translation_cm.z() > 0,
                "{}: translation_cm[2] = {} is not positive (the face must be in front of the camera)", where,
                s.translation_cm.z());
    check_all_in(s.displacement_px.data(), s.displacement_px.size(), "displacement_px", kLandmarkPxRange);
    check_all_in(s.landmarks_px.data(), s.landmarks_px.size(), "landmarks_px", kLandmarkPxRange);
    check_in(s.fit_residual, "fit_residual", -1, {0, 1e6});
    GOMBF_CHECK(s.pixel_origin == 0 || s.pixel_origin == 1, "{}: pixel_origin = {} is not 0 or 1", where,
                s.pixel_origin);
    GOMBF_CHECK(std::isfinite(s.image_scale) && s.image_scale > 0.01 && s.image_scale <= 16,
                "{}: image_scale = {} is not in (0.01, 16]", where, s.image_scale);
  }
}

std::vector<uint8_t> EncodeTrainingSet(const TrainingSet& set, const std::filesystem::path& folder) {
  const auto base = Normalised(folder.empty() ? std::filesystem::path(".") : folder);
  ByteWriter head;
  head.Put<uint64_t>(set.model_fingerprint);
  head.Put<uint64_t>(set.expression_names.size());
  for (const auto& expression : set.expression_names) head.PutString(expression);
  head.Put<uint64_t>(set.samples.size());

  ByteWriter samples;
  for (const TrainingSample& s : set.samples) {
    if (s.image.empty()) {
      samples.Put<uint8_t>(static_cast<uint8_t>(PathKind::kEmpty));
      samples.PutString("");
    } else {
      const auto image = Normalised(s.image);
      const auto relative = RelativeBelow(image, base);
      if (!relative.empty()) {
        samples.Put<uint8_t>(static_cast<uint8_t>(PathKind::kRelativeToFile));
        samples.PutString(relative.generic_string());
      } else {
        samples.Put<uint8_t>(static_cast<uint8_t>(PathKind::kAbsolute));
        samples.PutString(image.string());
      }
    }
    // The camera field by field, as the format has always stored it.
    samples.Put<double>(s.camera.focal_length_px);
    samples.Put<double>(s.camera.cx);
    samples.Put<double>(s.camera.cy);
    samples.Put<int32_t>(s.camera.width);
    samples.Put<int32_t>(s.camera.height);
    PutDoubles(samples, s.identity.data(), s.identity.size());
    PutDoubles(samples, s.expression.data(), s.expression.size());
    const Eigen::Vector3d rotation = s.rotation.AsVector();  // yaw, pitch, roll
    PutDoubles(samples, rotation.data(), 3);
    PutDoubles(samples, s.translation_cm.data(), 3);
    PutDoubles(samples, s.displacement_px.data(), s.displacement_px.size());
    PutDoubles(samples, s.landmarks_px.data(), s.landmarks_px.size());
    samples.Put<double>(s.fit_residual);
    samples.PutString(s.source);
    samples.Put<double>(s.pixel_origin);
    samples.Put<uint8_t>(s.mirrored ? 1 : 0);
    samples.Put<double>(s.image_scale);
  }
  Container container{.magic = kTrainingSetMagic, .version = kTrainingSetVersion, .sections = {}};
  container.sections.push_back({kHeadTag, std::move(head.bytes())});
  container.sections.push_back({kSamplesTag, std::move(samples.bytes())});
  return EncodeContainer(container);
}

TrainingSet DecodeTrainingSet(std::span<const uint8_t> bytes, const std::filesystem::path& folder,
                              const std::string& name) {
  const Container container = DecodeContainer(bytes, kTrainingSetMagic, 1, kTrainingSetVersion, name);
  const auto base = Normalised(folder.empty() ? std::filesystem::path(".") : folder);
  TrainingSet set;
  ByteReader head(container.Section(kHeadTag, name).bytes, name + " [HEAD]");
  set.model_fingerprint = head.Get<uint64_t>();
  const uint64_t expression_count = head.Get<uint64_t>();
  GOMBF_CHECK(expression_count <= head.Remaining() / sizeof(uint64_t), "{}: corrupt: {} expression names", name,
              expression_count);
  for (uint64_t i = 0; i < expression_count; ++i) set.expression_names.push_back(head.GetString());
  const uint64_t sample_count = head.Get<uint64_t>();
  head.ExpectEnd();

  ByteReader reader(container.Section(kSamplesTag, name).bytes, name + " [SMPL]");
  // Each record takes well over 8 bytes; this bounds the reservation for a corrupt count.
  GOMBF_CHECK(sample_count <= reader.Remaining() / 8, "{}: corrupt: {} samples in {} bytes", name, sample_count,
              reader.Remaining());
  set.samples.resize(sample_count);
  for (uint64_t i = 0; i < sample_count; ++i) {
    TrainingSample& s = set.samples[i];
    const auto kind = static_cast<PathKind>(reader.Get<uint8_t>());
    const std::string image = reader.GetString();
    switch (kind) {
      case PathKind::kEmpty: GOMBF_CHECK(image.empty(), "{}: sample {}: corrupt image path", name, i); break;
      case PathKind::kRelativeToFile: s.image = (base / image).lexically_normal(); break;
      case PathKind::kAbsolute: s.image = image; break;
      default: Fail("{}: sample {}: unknown image path kind {}", name, i, static_cast<int>(kind));
    }
    s.camera.focal_length_px = reader.Get<double>();
    s.camera.cx = reader.Get<double>();
    s.camera.cy = reader.Get<double>();
    s.camera.width = reader.Get<int32_t>();
    s.camera.height = reader.Get<int32_t>();
    s.identity = GetDynamic(reader);
    s.expression = GetDynamic(reader);
    s.rotation = EulerAngles::FromVector(GetFixed<Eigen::Vector3d>(reader, name, i, "rotation"));
    s.translation_cm = GetFixed<Eigen::Vector3d>(reader, name, i, "translation_cm");
    s.displacement_px = GetFixed<Landmarks2D>(reader, name, i, "displacement_px");
    s.landmarks_px = GetFixed<Landmarks2D>(reader, name, i, "landmarks_px");
    s.fit_residual = reader.Get<double>();
    s.source = reader.GetString();
    if (container.version >= 2) {
      s.pixel_origin = reader.Get<double>();
      const uint8_t mirrored = reader.Get<uint8_t>();
      GOMBF_CHECK(mirrored <= 1, "{}: sample {}: corrupt mirror flag {}", name, i, mirrored);
      s.mirrored = mirrored == 1;
      s.image_scale = reader.Get<double>();
    } else {
      // Version 1 kept the labels' own convention without saying which: gombf label wrote .pts values
      // (1-based), gombf synth its renderer's 0-based pixel centres.
      s.pixel_origin = s.source.starts_with("synth") ? 0.0 : 1.0;
    }
  }
  reader.ExpectEnd();
  ValidateTrainingSet(set, name);
  return set;
}

}  // namespace detail

void WriteTrainingSet(const std::filesystem::path& path, const TrainingSet& set) {
  // Validate before writing: a NaN label would otherwise surface only when training reads the file.
  detail::ValidateTrainingSet(set, path.string());
  WriteFileAtomically(path, detail::EncodeTrainingSet(set, path.parent_path()));
}

TrainingSample WithPixelOrigin(const TrainingSample& sample, double pixel_origin) {
  TrainingSample moved = sample;
  const double shift = pixel_origin - sample.pixel_origin;
  if (shift == 0) return moved;
  moved.landmarks_px.array() += shift;
  moved.camera.cx += shift;
  moved.camera.cy += shift;
  moved.pixel_origin = pixel_origin;
  return moved;
}

TrainingSet ReadTrainingSet(const std::filesystem::path& path) {
  CheckReadableFile(path, "training set");
  const auto bytes = ReadFileBytes(path);
  return detail::DecodeTrainingSet(bytes, path.parent_path(), path.string());
}

TrainingSet ReadTrainingSets(const std::vector<std::filesystem::path>& paths) {
  GOMBF_CHECK(!paths.empty(), "no training-set files given");
  TrainingSet all = ReadTrainingSet(paths.front());
  for (size_t f = 1; f < paths.size(); ++f) {
    TrainingSet next = ReadTrainingSet(paths[f]);
    GOMBF_CHECK(next.model_fingerprint == all.model_fingerprint,
                "{}: made with a different face model (fingerprint {:016x}, {} has {:016x})", paths[f].string(),
                next.model_fingerprint, paths.front().string(), all.model_fingerprint);
    if (next.expression_names != all.expression_names) {
      size_t first = 0;
      while (first < next.expression_names.size() && first < all.expression_names.size() &&
             next.expression_names[first] == all.expression_names[first])
        ++first;
      Fail("{}: expression names differ from {}: {} names vs {}, first difference at index {} ('{}' vs '{}')",
           paths[f].string(), paths.front().string(), next.expression_names.size(), all.expression_names.size(), first,
           first < next.expression_names.size() ? next.expression_names[first] : "",
           first < all.expression_names.size() ? all.expression_names[first] : "");
    }
    if (!all.samples.empty() && !next.samples.empty())
      GOMBF_CHECK(next.samples.front().identity.size() == all.samples.front().identity.size(),
                  "{}: identity has {} coefficients, {} has {}", paths[f].string(),
                  next.samples.front().identity.size(), paths.front().string(), all.samples.front().identity.size());
    all.samples.insert(all.samples.end(), std::make_move_iterator(next.samples.begin()),
                       std::make_move_iterator(next.samples.end()));
  }
  return WithCommonPixelOrigin(std::move(all));
}

TrainingSet WithCommonPixelOrigin(TrainingSet set) {
  size_t zero_based = 0;
  for (const auto& sample : set.samples) zero_based += sample.pixel_origin == 0 ? 1 : 0;
  const double origin = 2 * zero_based > set.samples.size() ? 0.0 : 1.0;
  for (auto& sample : set.samples) sample = WithPixelOrigin(sample, origin);
  return set;
}

bool IsHeldOutImage(const std::filesystem::path& image) {
  const std::string name = image.filename().string();
  // FNV-1a: stable across platforms and library versions (std::hash is not).
  uint64_t hash = 0xcbf29ce484222325ull;
  for (unsigned char c : name) hash = (hash ^ c) * 0x100000001b3ull;
  return hash % 5 == 0;
}

}  // namespace gombf
