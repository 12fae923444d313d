#include "gombf/io/aflw_mat.h"

#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "gombf/core/binary_file.h"
#include "gombf/core/error.h"
#include "gombf/core/readable_file.h"

namespace gombf {

namespace {

struct MatCloser {
  void operator()(mat_t* mat) const { Mat_Close(mat); }
};
struct VarFreer {
  void operator()(matvar_t* var) const { Mat_VarFree(var); }
};

template <typename T>
void CopyAs(const void* data, size_t count, double* out) {
  const T* values = static_cast<const T*>(data);
  for (size_t i = 0; i < count; ++i) out[i] = static_cast<double>(values[i]);
}

// A real numeric 2-D variable as a column-major double matrix. Negative expected sizes mean "any".
// `transposable`: a vector stored as a row is accepted for an expected column and vice versa.
Eigen::MatrixXd ReadMatrix(mat_t* mat, const std::string& file, const char* name, long rows, long cols,
                           bool transposable = false) {
  std::unique_ptr<matvar_t, VarFreer> var(Mat_VarRead(mat, name));
  GOMBF_CHECK(var != nullptr, "{}: variable '{}' is missing", file, name);
  GOMBF_CHECK(var->rank == 2, "{}: variable '{}' has {} dimensions, expected 2", file, name, var->rank);
  GOMBF_CHECK(!var->isComplex, "{}: variable '{}' is complex, expected real numbers", file, name);
  const long stored_rows = static_cast<long>(var->dims[0]), stored_cols = static_cast<long>(var->dims[1]);
  const auto matches = [](long want, long have) { return want < 0 || want == have; };
  const bool direct = matches(rows, stored_rows) && matches(cols, stored_cols);
  const bool transposed = transposable && matches(rows, stored_cols) && matches(cols, stored_rows);
  GOMBF_CHECK(direct || transposed, "{}: variable '{}' is {}×{}, expected {}×{}", file, name, stored_rows, stored_cols,
              rows < 0 ? std::string("N") : std::to_string(rows), cols < 0 ? std::string("N") : std::to_string(cols));
  Eigen::MatrixXd values(stored_rows, stored_cols);
  const size_t count = static_cast<size_t>(stored_rows * stored_cols);
  GOMBF_CHECK(var->data != nullptr || count == 0, "{}: variable '{}' has no data", file, name);
  switch (var->class_type) {
    case MAT_C_DOUBLE: CopyAs<double>(var->data, count, values.data()); break;
    case MAT_C_SINGLE: CopyAs<float>(var->data, count, values.data()); break;
    case MAT_C_INT8: CopyAs<int8_t>(var->data, count, values.data()); break;
    case MAT_C_UINT8: CopyAs<uint8_t>(var->data, count, values.data()); break;
    case MAT_C_INT16: CopyAs<int16_t>(var->data, count, values.data()); break;
    case MAT_C_UINT16: CopyAs<uint16_t>(var->data, count, values.data()); break;
    case MAT_C_INT32: CopyAs<int32_t>(var->data, count, values.data()); break;
    case MAT_C_UINT32: CopyAs<uint32_t>(var->data, count, values.data()); break;
    default:
      Fail("{}: variable '{}' is not a numeric array (matio class {})", file, name, static_cast<int>(var->class_type));
  }
  for (size_t i = 0; i < count; ++i)
    GOMBF_CHECK(std::isfinite(values.data()[i]), "{}: variable '{}' element {} is not finite", file, name, i);
  if (!direct) values.transposeInPlace();
  return values;
}

// AFLW2000-3D and 300W-3D ship MATLAB 5 files. Their structure is walked here before matio sees them:
// matio trusts the sizes a file declares (a 3 KB file declaring a 3×10⁹ matrix made it allocate 3.7 GB;
// found by aflw_mat_fuzz), its MATLAB 4 reader takes any bytes for a header, and version 7.3 files are
// HDF5. Checked: the 128-byte header (endian mark, version 0x0100); every data element fits in the file
// (compressed ones inflate to at most kMaxInflatedBytes and hold one element that fits); every matrix's
// dimensions are non-negative, at most 32 of them, and its values fit in its bytes.
constexpr size_t kMaxInflatedBytes = 64 << 20;
constexpr uint32_t kMiInt32 = 5, kMiUInt32 = 6, kMiMatrix = 14, kMiCompressed = 15;

struct MatWalker {
  const std::string& file;
  bool swap;  // big-endian file

  uint32_t U32(const uint8_t* p) const {
    uint32_t v;
    std::memcpy(&v, p, 4);
    return swap ? __builtin_bswap32(v) : v;
  }
  // A tag at `p` (within `size` bytes): type, payload bytes, header bytes (8, or 4 for a small element).
  struct Tag {
    uint32_t type;
    uint64_t bytes;
    size_t header;
  };
  Tag ReadTag(const uint8_t* p, size_t size, const char* where, size_t offset) const {
    GOMBF_CHECK(size >= 8, "{}: damaged .mat file ({} at byte {}: {} bytes left, a data element needs 8)", file, where,
                offset, size);
    const uint32_t first = U32(p);
    if ((first >> 16) != 0) {  // small data element: at most 4 bytes of data, in the tag's second word
      const Tag tag{first & 0xffff, first >> 16, 4};
      GOMBF_CHECK(tag.bytes <= 4,
                  "{}: damaged .mat file ({} at byte {}: a small data element declares {} bytes, at most 4 fit)", file,
                  where, offset, tag.bytes);
      return tag;
    }
    const Tag tag{first, U32(p + 4), 8};
    GOMBF_CHECK(tag.bytes <= size - 8, "{}: damaged .mat file ({} at byte {} declares {} bytes, {} are left)", file,
                where, offset, tag.bytes, size - 8);
    return tag;
  }
  // One miMATRIX payload: array flags, dimensions, name, data.
  void CheckMatrix(const uint8_t* p, size_t size, size_t offset) const {
    const Tag flags = ReadTag(p, size, "array flags", offset);
    GOMBF_CHECK(flags.type == kMiUInt32 && flags.bytes == 8,
                "{}: damaged .mat file (matrix at byte {}: bad array flags)", file, offset);
    const size_t after_flags = flags.header + flags.bytes;  // within `size`: ReadTag checked it
    const Tag dims = ReadTag(p + after_flags, size - after_flags, "dimensions", offset + after_flags);
    GOMBF_CHECK(dims.type == kMiInt32 && dims.bytes % 4 == 0 && dims.bytes >= 8 && dims.bytes <= 32 * 4,
                "{}: damaged .mat file (matrix at byte {}: {} bytes of dimensions)", file, offset, dims.bytes);
    const uint8_t* d = p + after_flags + dims.header;
    double values = 1;
    for (uint64_t i = 0; i < dims.bytes / 4; ++i) {
      const auto dim = static_cast<int32_t>(U32(d + 4 * i));
      GOMBF_CHECK(dim >= 0, "{}: damaged .mat file (matrix at byte {}: dimension {} is {})", file, offset, i, dim);
      values *= dim;
    }
    // Every value takes at least one byte (MATLAB stores doubles as int8 when it can).
    GOMBF_CHECK(values <= static_cast<double>(size),
                "{}: damaged .mat file (matrix at byte {} declares {} values in {} bytes)", file, offset, values, size);
    // The rest (name, real and imaginary data, cells, fields) are sub-elements, each of which must fit:
    // matio allocates what a tag declares (an 842 MB name length in a 2.5 KB file, found by aflw_mat_fuzz).
    size_t at = (after_flags + dims.header + dims.bytes + 7) / 8 * 8;
    while (at < size) {
      const Tag tag = ReadTag(p + at, size - at, "matrix sub-element", offset + at);
      if (tag.type == kMiMatrix) CheckMatrix(p + at + tag.header, tag.bytes, offset + at + tag.header);
      at = (at + tag.header + tag.bytes + 7) / 8 * 8;
    }
  }
  void CheckElements(const uint8_t* p, size_t size, size_t base, bool inside_compressed) const {
    size_t at = 0;
    int elements = 0;
    while (at < size) {
      if (!inside_compressed && size - at < 8) break;  // trailing padding
      const Tag tag = ReadTag(p + at, size - at, "data element", base + at);
      GOMBF_CHECK(++elements <= 10000, "{}: damaged .mat file (more than 10000 variables)", file);
      const uint8_t* payload = p + at + tag.header;
      if (tag.type == kMiCompressed) {
        GOMBF_CHECK(!inside_compressed, "{}: damaged .mat file (compressed element inside a compressed one)", file);
        std::vector<uint8_t> inflated = Inflate(payload, tag.bytes, base + at);
        CheckElements(inflated.data(), inflated.size(), 0, true);
      } else if (tag.type == kMiMatrix) {
        CheckMatrix(payload, tag.bytes, base + at + tag.header);
      }
      at += tag.header + tag.bytes;
      if (!inside_compressed && tag.type != kMiCompressed) at = (at + 7) / 8 * 8;  // 64-bit alignment
      if (inside_compressed) break;  // one element per compressed stream; the rest is ignored by matio too
    }
  }
  std::vector<uint8_t> Inflate(const uint8_t* data, uint64_t size, size_t offset) const {
    z_stream stream{};
    GOMBF_CHECK(inflateInit(&stream) == Z_OK, "{}: cannot start zlib", file);
    stream.next_in = const_cast<uint8_t*>(data);
    stream.avail_in = static_cast<uInt>(size);
    std::vector<uint8_t> out;
    int status = Z_OK;
    while (status == Z_OK) {
      if (out.size() >= kMaxInflatedBytes) break;
      const size_t before = out.size();
      out.resize(std::min(kMaxInflatedBytes, std::max<size_t>(4096, 2 * out.size())));
      stream.next_out = out.data() + before;
      stream.avail_out = static_cast<uInt>(out.size() - before);
      status = inflate(&stream, Z_NO_FLUSH);
      out.resize(out.size() - stream.avail_out);
      if (status == Z_BUF_ERROR && stream.avail_in == 0) break;  // the stream is cut; matio reports it
    }
    inflateEnd(&stream);
    GOMBF_CHECK(status == Z_OK || status == Z_STREAM_END || status == Z_BUF_ERROR,
                "{}: damaged .mat file (compressed element at byte {} does not inflate)", file, offset);
    GOMBF_CHECK(out.size() < kMaxInflatedBytes || status == Z_STREAM_END,
                "{}: damaged .mat file (compressed element at byte {} inflates to more than {} MB)", file, offset,
                kMaxInflatedBytes >> 20);
    return out;
  }
};

void CheckMatlab5File(const std::filesystem::path& path, const std::string& file) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  GOMBF_CHECK(bytes.size() >= 128, "{}: not a MATLAB 5 .mat file ({} bytes, shorter than the 128-byte MATLAB 5 header)",
              file, bytes.size());
  const bool little = std::memcmp(bytes.data() + 126, "IM", 2) == 0,
             big = std::memcmp(bytes.data() + 126, "MI", 2) == 0;
  GOMBF_CHECK(little || big, "{}: not a MATLAB 5 .mat file (no 'MI' endian mark at byte 126)", file);
  const unsigned version = little ? (bytes[125] << 8 | bytes[124]) : (bytes[124] << 8 | bytes[125]);
  GOMBF_CHECK(version == 0x0100, "{}: MATLAB .mat version 0x{:04x} is not read (only MATLAB 5 files, version 0x0100{})",
              file, version, version == 0x0200 ? "; this is a version 7.3 (HDF5) file: save it with -v7" : "");
  MatWalker{file, big}.CheckElements(bytes.data() + 128, bytes.size() - 128, 128, false);
}

}  // namespace

AflwAnnotation ReadAflwMat(const std::filesystem::path& path) {
  const std::string file = path.string();
  CheckReadableFile(path, ".mat file");
  CheckMatlab5File(path, file);
  std::unique_ptr<mat_t, MatCloser> mat(Mat_Open(file.c_str(), MAT_ACC_RDONLY));
  GOMBF_CHECK(mat != nullptr, "{}: cannot open as a MATLAB .mat file (damaged or not a .mat)", file);
  AflwAnnotation annotation;
  annotation.file = path;
  for (const char* extension : {".jpg", ".png", ".jpeg"}) {
    auto image = path;
    image.replace_extension(extension);
    if (std::filesystem::is_regular_file(image)) {
      annotation.image = image;
      break;
    }
  }
  annotation.pt3d_68 = ReadMatrix(mat.get(), file, "pt3d_68", 3, kNumLandmarks);
  annotation.pt2d = ReadMatrix(mat.get(), file, "pt2d", 2, -1);
  annotation.pose_para = ReadMatrix(mat.get(), file, "Pose_Para", 1, 7, true);
  annotation.shape_para = ReadMatrix(mat.get(), file, "Shape_Para", kAflwShapeParameters, 1, true);
  annotation.exp_para = ReadMatrix(mat.get(), file, "Exp_Para", kAflwExpressionParameters, 1, true);
  return annotation;
}

}  // namespace gombf
