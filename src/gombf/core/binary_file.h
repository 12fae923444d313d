// The one binary container behind every gombf file (.gfm face model, .gds training set, .gmbf tracker).
//
// Layout (all integers little-endian):
//   magic      8 bytes   e.g. "GOMBFGFM"
//   version    u32       format version of that file kind
//   sections   u32       number of sections
//   per section: tag (4 bytes ASCII), size (u64), payload bytes
//   crc32      u32       zlib CRC-32 of every byte before it
// Readers check magic, version, every size against the bytes left, and the checksum, before any
// payload is interpreted, so a truncated or bit-flipped file fails with a message naming the file.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "gombf/core/error.h"
#include "gombf/core/huge_page_allocator.h"

namespace gombf {

// Appends plain values, strings and arrays to a byte buffer.
class ByteWriter {
 public:
  template <typename T>
  requires std::is_trivially_copyable_v<T>
  void Put(const T& value) {
    const auto* bytes = reinterpret_cast<const uint8_t*>(&value);
    buffer_.insert(buffer_.end(), bytes, bytes + sizeof(T));
  }
  void PutString(std::string_view text);
  template <typename T>
  requires std::is_trivially_copyable_v<T>
  void PutArray(std::span<const T> values) {
    Put<uint64_t>(values.size());
    const auto* bytes = reinterpret_cast<const uint8_t*>(values.data());
    buffer_.insert(buffer_.end(), bytes, bytes + values.size_bytes());
  }
  template <typename T, typename Allocator>
  void PutVector(const std::vector<T, Allocator>& values) {
    PutArray(std::span<const T>(values));
  }
  // Any dense Eigen matrix: rows, cols, then the coefficients in column-major order.
  template <typename Derived>
  void PutMatrix(const Eigen::DenseBase<Derived>& matrix) {
    using Scalar = typename Derived::Scalar;
    Put<uint64_t>(matrix.rows());
    Put<uint64_t>(matrix.cols());
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> dense = matrix;
    const auto* bytes = reinterpret_cast<const uint8_t*>(dense.data());
    buffer_.insert(buffer_.end(), bytes, bytes + sizeof(Scalar) * dense.size());
  }
  const std::vector<uint8_t>& bytes() const { return buffer_; }
  std::vector<uint8_t>& bytes() { return buffer_; }

 private:
  std::vector<uint8_t> buffer_;
};

// Reads back what ByteWriter wrote; every read is bounds-checked and names the context on failure.
class ByteReader {
 public:
  ByteReader(std::span<const uint8_t> bytes, std::string context) : bytes_(bytes), context_(std::move(context)) {}

  template <typename T>
  requires std::is_trivially_copyable_v<T> T Get() {
    Need(sizeof(T), "value");
    T value;
    std::memcpy(&value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }
  std::string GetString();
  // The next `count` raw bytes (a view into the buffer), bounds-checked.
  std::span<const uint8_t> GetBytes(size_t count);
  template <typename T, typename Allocator = std::allocator<T>>
  requires std::is_trivially_copyable_v<T> std::vector<T, Allocator> GetVector() {
    const uint64_t count = Get<uint64_t>();
    GOMBF_CHECK(count <= Remaining() / std::max<size_t>(sizeof(T), 1),
                "{}: array of {} elements does not fit in the {} bytes left", context_, count, Remaining());
    std::vector<T, Allocator> values(count);
    // memcpy from/to the null data() of an empty array is undefined behaviour (found by training_set_fuzz).
    if (count > 0) std::memcpy(values.data(), bytes_.data() + offset_, count * sizeof(T));
    offset_ += count * sizeof(T);
    return values;
  }
  template <typename Scalar>
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> GetMatrix() {
    const uint64_t rows = Get<uint64_t>();
    const uint64_t cols = Get<uint64_t>();
    GOMBF_CHECK(rows < (1ull << 32) && cols < (1ull << 32) && rows * cols <= Remaining() / sizeof(Scalar),
                "{}: matrix of {}x{} does not fit in the {} bytes left", context_, rows, cols, Remaining());
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> matrix(rows, cols);
    AdviseHugePages(matrix.data(), rows * cols * sizeof(Scalar));  // before its pages are first written
    if (rows * cols > 0) std::memcpy(matrix.data(), bytes_.data() + offset_, rows * cols * sizeof(Scalar));
    offset_ += rows * cols * sizeof(Scalar);
    return matrix;
  }
  // Reads a matrix and checks its shape (-1 means any).
  template <typename Scalar>
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> GetMatrix(int64_t rows, int64_t cols, std::string_view what) {
    auto matrix = GetMatrix<Scalar>();
    GOMBF_CHECK((rows < 0 || matrix.rows() == rows) && (cols < 0 || matrix.cols() == cols),
                "{}: {} has shape {}x{}, expected {}x{}", context_, what, matrix.rows(), matrix.cols(), rows, cols);
    return matrix;
  }
  size_t Remaining() const { return bytes_.size() - offset_; }
  bool AtEnd() const { return offset_ == bytes_.size(); }
  // Fails unless every byte was consumed (a section with trailing bytes is corrupt).
  void ExpectEnd() const;
  const std::string& context() const { return context_; }

 private:
  void Need(size_t count, std::string_view what) const;
  std::span<const uint8_t> bytes_;
  std::string context_;
  size_t offset_ = 0;
};

struct ContainerSection {
  std::string tag;  // 4 ASCII characters
  std::vector<uint8_t> bytes;
};
// A section from what a ByteWriter wrote.
ContainerSection MakeSection(std::string tag, ByteWriter&& writer);

// A whole container in memory.
struct Container {
  std::string magic;  // exactly 8 characters
  uint32_t version = 0;
  std::vector<ContainerSection> sections;

  // The section with this tag; fails naming the file and the tag when it is missing.
  const ContainerSection& Section(std::string_view tag, std::string_view file_for_errors) const;
  bool HasSection(std::string_view tag) const;
};

// A validated container whose section payloads are views into the caller's buffer (no copy): for
// large files (the 40 MB face model) that are decoded once right after reading.
struct ContainerSectionView {
  std::string tag;
  std::span<const uint8_t> bytes;
};
struct ContainerView {
  std::string magic;
  uint32_t version = 0;
  std::vector<ContainerSectionView> sections;

  const ContainerSectionView& Section(std::string_view tag, std::string_view file_for_errors) const;
  bool HasSection(std::string_view tag) const;
  // A reader over the section with this tag whose errors start "FILE section TAG" (every gombf format's
  // sections are read through this).
  ByteReader SectionReader(std::string_view tag, std::string_view file_for_errors) const;
};

// Serialises, with checksum. Writes to a temporary file beside `path` and renames it into place, so a
// crash or interrupt never leaves a half-written file under the final name.
void WriteContainer(const std::filesystem::path& path, const Container& container);
std::vector<uint8_t> EncodeContainer(const Container& container);

// Parses and validates. `expected_magic` must match; versions outside [min_version, max_version] are
// rejected with a message that says which versions this build reads.
Container ReadContainer(const std::filesystem::path& path, std::string_view expected_magic, uint32_t min_version,
                        uint32_t max_version);
Container DecodeContainer(std::span<const uint8_t> bytes, std::string_view expected_magic, uint32_t min_version,
                          uint32_t max_version, const std::string& name_for_errors);

// Same checks as DecodeContainer; the views stay valid as long as `bytes` does.
ContainerView DecodeContainerView(std::span<const uint8_t> bytes, std::string_view expected_magic, uint32_t min_version,
                                  uint32_t max_version, const std::string& name_for_errors);

uint32_t Crc32(std::span<const uint8_t> bytes);
// 64-bit FNV-1a fingerprint, used to tie trackers and training sets to the face model they were made with.
uint64_t Fingerprint64(std::span<const uint8_t> bytes, uint64_t seed = 0xcbf29ce484222325ull);

std::vector<uint8_t> ReadFileBytes(const std::filesystem::path& path);

// A read-only memory map of a whole file: its bytes without a copy (the page cache backs them).
// For large files decoded once right after opening (the 40 MB face model loads ~20 % faster than
// through ReadFileBytes). Fails naming the file.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::span<const uint8_t> bytes() const { return {data_, size_}; }

 private:
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
};
// Writes atomically (temporary file + rename).
void WriteFileAtomically(const std::filesystem::path& path, std::span<const uint8_t> bytes);
void WriteTextFileAtomically(const std::filesystem::path& path, std::string_view text);

}  // namespace gombf
