#include "gombf/io/training_set.h"

#include <cmath>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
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

void CheckFinite(const double* values, size_t count, const std::string& name, size_t sample, const char* field) {
  for (size_t i = 0; i < count; ++i)
    GOMBF_CHECK(std::isfinite(values[i]), "{}: sample {}: {}[{}] is not finite ({})", name, sample, field, i,
                values[i]);
}

void CheckFinite(double value, const std::string& name, size_t sample, const char* field) {
  GOMBF_CHECK(std::isfinite(value), "{}: sample {}: {} is not finite ({})", name, sample, field, value);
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
    GOMBF_CHECK(s.identity.size() == identity_dim,
                "{}: sample {}: identity has {} coefficients but sample 0 has {}", name, i, s.identity.size(),
                identity_dim);
    GOMBF_CHECK(static_cast<size_t>(s.expression.size()) == expression_dim,
                "{}: sample {}: expression has {} coefficients but the set names {} expressions", name, i,
                s.expression.size(), expression_dim);
    GOMBF_CHECK(s.width >= 0 && s.height >= 0, "{}: sample {}: negative image size {}x{}", name, i, s.width,
                s.height);
    CheckFinite(s.focal_length_px, name, i, "focal_length_px");
    CheckFinite(s.cx, name, i, "cx");
    CheckFinite(s.cy, name, i, "cy");
    CheckFinite(s.identity.data(), s.identity.size(), name, i, "identity");
    CheckFinite(s.expression.data(), s.expression.size(), name, i, "expression");
    CheckFinite(s.rotation.data(), 3, name, i, "rotation");
    CheckFinite(s.translation_cm.data(), 3, name, i, "translation_cm");
    CheckFinite(s.displacement_px.data(), s.displacement_px.size(), name, i, "displacement_px");
    CheckFinite(s.landmarks_px.data(), s.landmarks_px.size(), name, i, "landmarks_px");
    CheckFinite(s.fit_residual, name, i, "fit_residual");
    GOMBF_CHECK(s.pixel_origin == 0 || s.pixel_origin == 1, "{}: sample {}: pixel origin {} (expected 0 or 1)", name, i,
                s.pixel_origin);
    GOMBF_CHECK(std::isfinite(s.image_scale) && s.image_scale > 0.01 && s.image_scale <= 16,
                "{}: sample {}: image scale {} (expected 0.01..16)", name, i, s.image_scale);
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
    samples.Put<double>(s.focal_length_px);
    samples.Put<double>(s.cx);
    samples.Put<double>(s.cy);
    samples.Put<int32_t>(s.width);
    samples.Put<int32_t>(s.height);
    PutDoubles(samples, s.identity.data(), s.identity.size());
    PutDoubles(samples, s.expression.data(), s.expression.size());
    PutDoubles(samples, s.rotation.data(), 3);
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
      case PathKind::kEmpty:
        GOMBF_CHECK(image.empty(), "{}: sample {}: corrupt image path", name, i);
        break;
      case PathKind::kRelativeToFile: s.image = (base / image).lexically_normal(); break;
      case PathKind::kAbsolute: s.image = image; break;
      default: Fail("{}: sample {}: unknown image path kind {}", name, i, static_cast<int>(kind));
    }
    s.focal_length_px = reader.Get<double>();
    s.cx = reader.Get<double>();
    s.cy = reader.Get<double>();
    s.width = reader.Get<int32_t>();
    s.height = reader.Get<int32_t>();
    s.identity = GetDynamic(reader);
    s.expression = GetDynamic(reader);
    s.rotation = GetFixed<Eigen::Vector3d>(reader, name, i, "rotation");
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
  moved.cx += shift;
  moved.cy += shift;
  moved.pixel_origin = pixel_origin;
  return moved;
}

TrainingSet ReadTrainingSet(const std::filesystem::path& path) {
  GOMBF_CHECK(std::filesystem::exists(path), "{}: training set does not exist", path.string());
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
           paths[f].string(), paths.front().string(), next.expression_names.size(), all.expression_names.size(),
           first, first < next.expression_names.size() ? next.expression_names[first] : "",
           first < all.expression_names.size() ? all.expression_names[first] : "");
    }
    if (!all.samples.empty() && !next.samples.empty())
      GOMBF_CHECK(next.samples.front().identity.size() == all.samples.front().identity.size(),
                  "{}: identity has {} coefficients, {} has {}", paths[f].string(),
                  next.samples.front().identity.size(), paths.front().string(),
                  all.samples.front().identity.size());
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
