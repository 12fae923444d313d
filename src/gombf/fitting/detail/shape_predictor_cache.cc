#include "gombf/fitting/detail/shape_predictor_cache.h"

#include <dlib/revision.h>
#include <dlib/serialize.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/fitting/detail/cache_directory.h"

namespace gombf::detail {

namespace {

constexpr char kMagic[] = "GOMBFSPR";
constexpr uint32_t kVersion = 1;

// dlib's serialisation (dlib/serialize.h): an integer is a control byte (bit 7: negative, bits 0–3:
// the number of bytes that follow) and then its magnitude, little-endian; a float is the integers
// mantissa (int64) and exponent (int16) of dlib::float_details; a std::vector is its size and then its
// elements; a dlib::matrix is −rows, −columns and then its elements row by row.
class DlibReader {
 public:
  explicit DlibReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}

  int64_t Signed(size_t max_bytes) {
    const uint8_t control = Byte();
    const uint64_t magnitude = Magnitude(control & 0x0F, max_bytes);
    return (control & 0x80) ? -static_cast<int64_t>(magnitude) : static_cast<int64_t>(magnitude);
  }
  uint64_t Unsigned(size_t max_bytes) {
    const uint8_t control = Byte();
    GOMBF_CHECK((control & 0x80) == 0, "dlib stream: negative value at byte {} where an unsigned one belongs",
                offset_ - 1);
    return Magnitude(control & 0x0F, max_bytes);
  }
  uint32_t Count(uint64_t limit, const char* what) {
    const uint64_t count = Unsigned(8);
    GOMBF_CHECK(count <= limit, "dlib stream: {} {} (at most {} expected)", count, what, limit);
    return static_cast<uint32_t>(count);
  }
  // dlib::float_details → float exactly as dlib converts it (ldexp of the mantissa cast to float).
  float Float() {
    GOMBF_CHECK(offset_ < bytes_.size() && (bytes_[offset_] & 0x70) == 0,
                "dlib stream: a float at byte {} is in dlib's old text format", offset_);
    const int64_t mantissa = Signed(8);
    const int64_t exponent = Signed(2);
    constexpr int64_t kInfinity = 32000, kNegativeInfinity = 32001;
    if (exponent < kInfinity) return std::ldexp(static_cast<float>(mantissa), static_cast<int>(exponent));
    if (exponent == kInfinity) return std::numeric_limits<float>::infinity();
    if (exponent == kNegativeInfinity) return -std::numeric_limits<float>::infinity();
    return std::numeric_limits<float>::quiet_NaN();
  }
  // A column vector's length (a dlib::matrix<float, 0, 1> header).
  uint32_t ColumnLength(uint64_t limit) {
    const int64_t rows = Signed(8), cols = Signed(8);
    GOMBF_CHECK(rows <= 0 && cols == -1 && -rows <= static_cast<int64_t>(limit),
                "dlib stream: a {}x{} matrix where a column of at most {} values belongs", -rows, -cols, limit);
    return static_cast<uint32_t>(-rows);
  }
  bool AtEnd() const { return offset_ == bytes_.size(); }
  size_t offset() const { return offset_; }

 private:
  uint8_t Byte() {
    GOMBF_CHECK(offset_ < bytes_.size(), "dlib stream: ends early at byte {}", offset_);
    return bytes_[offset_++];
  }
  uint64_t Magnitude(size_t size, size_t max_bytes) {
    GOMBF_CHECK(size >= 1 && size <= max_bytes, "dlib stream: an integer of {} bytes at byte {} (1..{} expected)", size,
                offset_ - 1, max_bytes);
    GOMBF_CHECK(bytes_.size() - offset_ >= size, "dlib stream: ends inside an integer at byte {}", offset_);
    uint64_t value = 0;
    for (size_t i = size; i-- > 0;) value = (value << 8) | bytes_[offset_ + i];
    offset_ += size;
    return value;
  }

  std::span<const uint8_t> bytes_;
  size_t offset_ = 0;
};

// Sets `size` on first sight and then requires every later one to equal it.
void RequireUniform(uint32_t& size, uint32_t seen, const char* what) {
  if (size == 0) size = seen;
  GOMBF_CHECK(seen == size && size > 0, "dlib stream: {} {} where {} came before (not a uniform predictor)", seen, what,
              size);
}

// A pixel whose encoding by dlib (nearest landmark of the initial shape, offset from it, in float) is
// exactly `anchor` and `offset`: l + offset rounded, else its nearest float neighbours.
dlib::vector<float, 2> PixelForEncoding(const dlib::matrix<float, 0, 1>& initial_shape, uint32_t anchor,
                                        dlib::vector<float, 2> offset) {
  const dlib::vector<float, 2> landmark = dlib::impl::location(initial_shape, anchor);
  const dlib::vector<float, 2> guess = landmark + offset;
  auto nudged = [](float value, int steps) {
    const float direction =
        steps > 0 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
    for (int i = 0; i < std::abs(steps); ++i) value = std::nextafter(value, direction);
    return value;
  };
  for (int step_x : {0, 1, -1, 2, -2}) {
    for (int step_y : {0, 1, -1, 2, -2}) {
      const dlib::vector<float, 2> pixel(nudged(guess.x(), step_x), nudged(guess.y(), step_y));
      const dlib::vector<float, 2> encoded = pixel - landmark;
      if (encoded.x() == offset.x() && encoded.y() == offset.y() &&
          dlib::impl::nearest_shape_point(initial_shape, pixel) == anchor)
        return pixel;
    }
  }
  Fail("shape predictor: no feature pixel is encoded as landmark {} + ({}, {})", anchor, offset.x(), offset.y());
}

template <typename T>
std::span<const T> SectionArray(const ContainerView& container, std::string_view tag, size_t count,
                                const std::string& name) {
  const auto& bytes = container.Section(tag, name).bytes;
  GOMBF_CHECK(bytes.size() == count * sizeof(T), "{} section {}: {} bytes, expected {}", name, tag, bytes.size(),
              count * sizeof(T));
  // Not aligned for T in general (sections start at any byte): BuildShapePredictor reads with memcpy.
  return {reinterpret_cast<const T*>(bytes.data()), count};
}

template <typename T>
ContainerSection ArraySection(std::string tag, const std::vector<T>& values) {
  const auto* bytes = reinterpret_cast<const uint8_t*>(values.data());
  return {std::move(tag), std::vector<uint8_t>(bytes, bytes + values.size() * sizeof(T))};
}

// What ties a cache to its source file: dlib's version, the file's path, size and modification time.
std::vector<uint8_t> SourceStamp(const std::filesystem::path& predictor_file) {
  ByteWriter w;
  w.Put<uint32_t>(DLIB_MAJOR_VERSION);
  w.Put<uint32_t>(DLIB_MINOR_VERSION);
  w.PutString(std::filesystem::weakly_canonical(predictor_file).string());
  w.Put<uint64_t>(std::filesystem::file_size(predictor_file));
  w.Put<int64_t>(std::filesystem::last_write_time(predictor_file).time_since_epoch().count());
  return w.bytes();
}

// The predictor reads its arrays in the mapped file, which it keeps open.
std::optional<FlatShapePredictor> ReadCache(const std::filesystem::path& cache_file,
                                            const std::filesystem::path& predictor_file) {
  try {
    auto mapped = std::make_shared<const MappedFile>(cache_file);
    const std::string name = cache_file.string();
    const ContainerView container = DecodeContainerView(mapped->bytes(), kMagic, kVersion, kVersion, name);
    const auto& stamp = container.Section("SRCE", name).bytes;
    const std::vector<uint8_t> expected = SourceStamp(predictor_file);
    if (stamp.size() != expected.size() || !std::equal(stamp.begin(), stamp.end(), expected.begin())) {
      spdlog::info("{}: made from another version of {}, decoding it again", name, predictor_file.string());
      return std::nullopt;
    }
    ByteReader r = container.SectionReader("SIZE", name);
    ShapePredictorView view;
    view.sizes = {r.Get<uint32_t>(), r.Get<uint32_t>(), r.Get<uint32_t>(), r.Get<uint32_t>(), r.Get<uint32_t>()};
    r.ExpectEnd();
    const ShapePredictorSizes& n = view.sizes;
    GOMBF_CHECK(n.parts >= 1 && n.parts <= 1000 && n.cascades >= 1 && n.cascades <= 1000 && n.trees >= 1 &&
                    n.trees <= 100000 && n.splits >= 1 && n.splits <= 65535 && n.features >= 1 && n.features <= 1000000,
                "{} section SIZE: {} parts, {} cascades, {} trees, {} splits, {} features", name, n.parts, n.cascades,
                n.trees, n.splits, n.features);
    const size_t trees = size_t{n.cascades} * n.trees;
    view.initial_shape = SectionArray<float>(container, "INIT", 2 * size_t{n.parts}, name);
    view.split_features = SectionArray<uint32_t>(container, "SPLT", trees * n.splits * 2, name);
    view.split_thresholds = SectionArray<float>(container, "THRS", trees * n.splits, name);
    view.leaf_values = SectionArray<float>(container, "LEAF", trees * (n.splits + 1) * 2 * n.parts, name);
    view.anchors = SectionArray<uint32_t>(container, "ANCH", size_t{n.cascades} * n.features, name);
    view.anchor_offsets = SectionArray<float>(container, "OFFS", size_t{n.cascades} * n.features * 2, name);
    return FlatShapePredictor(std::move(mapped), view);
  } catch (const std::exception& e) {
    spdlog::warn("{}: not used, decoding {} again: {}", cache_file.string(), predictor_file.string(), e.what());
    return std::nullopt;
  }
}

// Checked before the rebuild and its byte comparison (about a second), which only pay off when the
// cache can then be written.
bool CacheFolderWritable(const std::filesystem::path& cache_file) {
  std::error_code error;
  std::filesystem::create_directories(cache_file.parent_path(), error);
  return !error && ::access(cache_file.parent_path().c_str(), W_OK) == 0;
}

void WriteCache(const std::filesystem::path& cache_file, const std::filesystem::path& predictor_file,
                const ShapePredictorArrays& arrays) {
  try {
    Container container;
    container.magic = kMagic;
    container.version = kVersion;
    container.sections.push_back({"SRCE", SourceStamp(predictor_file)});
    ByteWriter sizes;
    for (uint32_t value :
         {arrays.sizes.parts, arrays.sizes.cascades, arrays.sizes.trees, arrays.sizes.splits, arrays.sizes.features})
      sizes.Put<uint32_t>(value);
    container.sections.push_back({"SIZE", sizes.bytes()});
    container.sections.push_back(ArraySection("INIT", arrays.initial_shape));
    container.sections.push_back(ArraySection("SPLT", arrays.split_features));
    container.sections.push_back(ArraySection("THRS", arrays.split_thresholds));
    container.sections.push_back(ArraySection("LEAF", arrays.leaf_values));
    container.sections.push_back(ArraySection("ANCH", arrays.anchors));
    container.sections.push_back(ArraySection("OFFS", arrays.anchor_offsets));
    WriteContainer(cache_file, container);
  } catch (const std::exception& e) {
    spdlog::debug("{}: cannot cache the shape predictor: {}", cache_file.string(), e.what());
  }
}

}  // namespace

ShapePredictorArrays ParseDlibShapePredictor(std::span<const uint8_t> bytes) {
  DlibReader in(bytes);
  GOMBF_CHECK(in.Signed(4) == 1, "dlib stream: not a version 1 dlib::shape_predictor");
  ShapePredictorArrays out;
  ShapePredictorSizes& n = out.sizes;
  const uint32_t shape_size = in.ColumnLength(2000);
  GOMBF_CHECK(shape_size >= 2 && shape_size % 2 == 0, "dlib stream: an initial shape of {} values", shape_size);
  n.parts = shape_size / 2;
  out.initial_shape.resize(shape_size);
  for (float& value : out.initial_shape) value = in.Float();

  n.cascades = in.Count(1000, "cascades");
  GOMBF_CHECK(n.cascades >= 1, "dlib stream: a predictor without cascades");
  for (uint32_t c = 0; c < n.cascades; ++c) {
    RequireUniform(n.trees, in.Count(100000, "trees in a cascade"), "trees in a cascade");
    for (uint32_t t = 0; t < n.trees; ++t) {
      RequireUniform(n.splits, in.Count(65535, "splits in a tree"), "splits in a tree");
      for (uint32_t s = 0; s < n.splits; ++s) {
        out.split_features.push_back(static_cast<uint32_t>(in.Unsigned(4)));
        out.split_features.push_back(static_cast<uint32_t>(in.Unsigned(4)));
        out.split_thresholds.push_back(in.Float());
      }
      const uint32_t leaves = in.Count(65536, "leaves in a tree");
      GOMBF_CHECK(leaves == n.splits + 1, "dlib stream: a tree with {} splits and {} leaves", n.splits, leaves);
      for (uint32_t l = 0; l < leaves; ++l) {
        GOMBF_CHECK(in.ColumnLength(shape_size) == shape_size, "dlib stream: a leaf of the wrong length");
        for (uint32_t v = 0; v < shape_size; ++v) out.leaf_values.push_back(in.Float());
      }
    }
  }
  GOMBF_CHECK(in.Count(1000, "anchor lists") == n.cascades, "dlib stream: anchor lists do not match the cascades");
  for (uint32_t c = 0; c < n.cascades; ++c) {
    RequireUniform(n.features, in.Count(1000000, "feature pixels in a cascade"), "feature pixels in a cascade");
    for (uint32_t f = 0; f < n.features; ++f) {
      const uint64_t anchor = in.Unsigned(8);
      GOMBF_CHECK(anchor < n.parts, "dlib stream: anchor landmark {} of {}", anchor, n.parts);
      out.anchors.push_back(static_cast<uint32_t>(anchor));
    }
  }
  GOMBF_CHECK(in.Count(1000, "offset lists") == n.cascades, "dlib stream: offset lists do not match the cascades");
  for (uint32_t c = 0; c < n.cascades; ++c) {
    GOMBF_CHECK(in.Count(1000000, "offsets in a cascade") == n.features, "dlib stream: offsets do not match anchors");
    for (uint32_t f = 0; f < 2 * n.features; ++f) out.anchor_offsets.push_back(in.Float());
  }
  for (uint32_t feature : out.split_features)
    GOMBF_CHECK(feature < n.features, "dlib stream: a split reads feature pixel {} of {}", feature, n.features);
  GOMBF_CHECK(in.AtEnd(), "dlib stream: {} bytes after the predictor", bytes.size() - in.offset());
  return out;
}

dlib::shape_predictor BuildShapePredictor(const ShapePredictorView& p) {
  CheckShapePredictorView(p);
  const ShapePredictorSizes& n = p.sizes;
  const size_t shape_size = 2 * size_t{n.parts};
  dlib::matrix<float, 0, 1> initial_shape(static_cast<long>(shape_size));
  std::memcpy(&initial_shape(0), p.initial_shape.data(), shape_size * sizeof(float));

  std::vector<std::vector<dlib::impl::regression_tree>> forests(n.cascades);
  const uint32_t* split = p.split_features.data();
  const float* threshold = p.split_thresholds.data();
  const float* leaf = p.leaf_values.data();
  for (auto& forest : forests) {
    forest.resize(n.trees);
    for (auto& tree : forest) {
      tree.splits.resize(n.splits);
      for (auto& node : tree.splits) {
        node.idx1 = LoadUnaligned(split);
        node.idx2 = LoadUnaligned(split + 1);
        node.thresh = LoadUnaligned(threshold++);
        split += 2;
      }
      tree.leaf_values.resize(n.splits + 1);
      for (auto& values : tree.leaf_values) {
        values.set_size(static_cast<long>(shape_size));
        std::memcpy(&values(0), leaf, shape_size * sizeof(float));
        leaf += shape_size;
      }
    }
  }
  std::vector<std::vector<dlib::vector<float, 2>>> pixels(n.cascades);
  for (uint32_t c = 0; c < n.cascades; ++c) {
    pixels[c].resize(n.features);
    for (uint32_t f = 0; f < n.features; ++f) {
      const size_t i = size_t{c} * n.features + f;
      const uint32_t anchor = LoadUnaligned(p.anchors.data() + i);  // no span[]: a reference must be aligned
      const float* offset = p.anchor_offsets.data() + 2 * i;
      pixels[c][f] = PixelForEncoding(initial_shape, anchor, {LoadUnaligned(offset), LoadUnaligned(offset + 1)});
    }
  }
  return dlib::shape_predictor(initial_shape, forests, pixels);
}

std::filesystem::path ShapePredictorCacheFile(const std::filesystem::path& predictor_file) {
  const std::filesystem::path dir = GombfCacheDirectory();
  if (dir.empty()) return {};
  const std::string path = std::filesystem::weakly_canonical(predictor_file).string();
  const uint64_t key = Fingerprint64({reinterpret_cast<const uint8_t*>(path.data()), path.size()});
  return dir / fmt::format("dlib-shape-predictor-{:016x}.gsp", key);
}

LoadedShapePredictor LoadShapePredictor(const std::filesystem::path& predictor_file,
                                        const std::filesystem::path& cache_file) {
  if (!cache_file.empty() && std::filesystem::exists(cache_file))
    if (auto cached = ReadCache(cache_file, predictor_file)) return std::move(*cached);
  const std::vector<uint8_t> bytes = ReadFileBytes(predictor_file);
  if (!cache_file.empty() && CacheFolderWritable(cache_file)) {
    // gombf's reader and the rebuild are trusted only when dlib writes the rebuilt predictor back as
    // exactly the file's bytes; otherwise dlib decodes it as always and nothing is cached.
    try {
      ShapePredictorArrays arrays = ParseDlibShapePredictor(bytes);
      std::ostringstream reserialised;
      dlib::serialize(BuildShapePredictor(arrays.View()), reserialised);
      const std::string text = reserialised.str();
      if (text.size() == bytes.size() && std::memcmp(text.data(), bytes.data(), bytes.size()) == 0) {
        WriteCache(cache_file, predictor_file, arrays);
        return FlatShapePredictor(std::move(arrays));
      }
      spdlog::debug("{}: the rebuilt predictor differs from the file; not cached", predictor_file.string());
    } catch (const std::exception& e) {
      spdlog::debug("{}: not cached: {}", predictor_file.string(), e.what());
    }
  }
  dlib::shape_predictor predictor;
  std::istringstream in(std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  dlib::deserialize(predictor, in);
  return predictor;
}

dlib::shape_predictor ToDlibShapePredictor(const LoadedShapePredictor& predictor) {
  if (const auto* flat = std::get_if<FlatShapePredictor>(&predictor)) return BuildShapePredictor(flat->view());
  return std::get<dlib::shape_predictor>(predictor);
}

}  // namespace gombf::detail
