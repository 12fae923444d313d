#include "gombf/io/aflw_mat.h"

#include <matio.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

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
  GOMBF_CHECK(direct || transposed, "{}: variable '{}' is {}×{}, expected {}×{}", file, name, stored_rows,
              stored_cols, rows < 0 ? std::string("N") : std::to_string(rows),
              cols < 0 ? std::string("N") : std::to_string(cols));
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
    default: Fail("{}: variable '{}' is not a numeric array (matio class {})", file, name, static_cast<int>(var->class_type));
  }
  for (size_t i = 0; i < count; ++i)
    GOMBF_CHECK(std::isfinite(values.data()[i]), "{}: variable '{}' element {} is not finite", file, name, i);
  if (!direct) values.transposeInPlace();
  return values;
}

// AFLW2000-3D and 300W-3D ship MATLAB 5 files. Anything else is refused here, before matio sees it: its
// MATLAB 4 reader would take any bytes for a header, and version 7.3 files are HDF5 (a large parser
// for a format these data sets never use).
void CheckMatlab5Header(const std::filesystem::path& path, const std::string& file) {
  char header[128] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(header, sizeof header);
  GOMBF_CHECK(in.gcount() == sizeof header,
              "{}: not a MATLAB 5 .mat file ({} bytes, shorter than the 128-byte MATLAB 5 header)", file, in.gcount());
  const bool little = std::memcmp(header + 126, "IM", 2) == 0, big = std::memcmp(header + 126, "MI", 2) == 0;
  GOMBF_CHECK(little || big, "{}: not a MATLAB 5 .mat file (no 'MI' endian mark at byte 126)", file);
  const unsigned version = little ? (static_cast<uint8_t>(header[125]) << 8 | static_cast<uint8_t>(header[124]))
                                  : (static_cast<uint8_t>(header[124]) << 8 | static_cast<uint8_t>(header[125]));
  GOMBF_CHECK(version == 0x0100, "{}: MATLAB .mat version 0x{:04x} is not read (only MATLAB 5 files, version 0x0100{})",
              file, version, version == 0x0200 ? "; this is a version 7.3 (HDF5) file: save it with -v7" : "");
}

}  // namespace

AflwAnnotation ReadAflwMat(const std::filesystem::path& path) {
  const std::string file = path.string();
  CheckReadableFile(path, ".mat file");
  CheckMatlab5Header(path, file);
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
