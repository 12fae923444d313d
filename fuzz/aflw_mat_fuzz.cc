// libFuzzer target for AFLW2000-3D / 300W-3D .mat labels (ReadAflwMat, matio behind it): any file must
// either give an annotation whose every value is finite and of the documented shape, or fail with
// gombf::Error — never crash or hang. matio reads only from a path, so each input is written to one
// file in /dev/shm (tmpfs) first.
//
// `aflw_mat_fuzz --make-corpus=DIR` writes a valid MATLAB 5 file (all five variables), a compressed
// one, and one with a variable missing.
#include <matio.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "gombf/core/error.h"
#include "gombf/io/aflw_mat.h"

namespace {

std::filesystem::path InputFile() {
  static const std::filesystem::path path =
      std::filesystem::path(std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp") /
      ("gombf-aflw-mat-fuzz-" + std::to_string(getpid()) + ".mat");
  return path;
}

void WriteMat(const std::filesystem::path& path, bool compressed, bool with_exp_para) {
  mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
  if (!mat) std::abort();
  const std::vector<std::tuple<const char*, size_t, size_t>> variables = {
      {"pt3d_68", 3, 68}, {"pt2d", 2, 21}, {"Pose_Para", 1, 7}, {"Shape_Para", 199, 1}, {"Exp_Para", 29, 1}};
  for (const auto& [name, rows, cols] : variables) {
    if (!with_exp_para && std::string(name) == "Exp_Para") continue;
    std::vector<double> data(rows * cols);
    for (size_t i = 0; i < data.size(); ++i) data[i] = 0.01 * static_cast<double>(i % 97);
    size_t dims[2] = {rows, cols};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0);
    Mat_VarWrite(mat, var, compressed ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE);
    Mat_VarFree(var);
  }
  Mat_Close(mat);
}

void WriteSeeds(const std::filesystem::path& dir) {
  WriteMat(dir / "plain.mat", false, true);
  WriteMat(dir / "compressed.mat", true, true);
  WriteMat(dir / "no-exp.mat", false, false);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  gombf::fuzz::MakeCorpusIfAsked(argc, argv, WriteSeeds);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = InputFile();
  {
    FILE* file = std::fopen(path.c_str(), "wb");
    if (!file) std::abort();
    if (size) std::fwrite(data, 1, size, file);
    std::fclose(file);
  }
  gombf::AflwAnnotation annotation;
  try {
    annotation = gombf::ReadAflwMat(path);
  } catch (const gombf::Error&) {
    return 0;
  }
  if (!annotation.pt3d_68.allFinite() || !annotation.pt2d.allFinite() || !annotation.pose_para.allFinite() ||
      !annotation.shape_para.allFinite() || !annotation.exp_para.allFinite())
    std::abort();
  if (annotation.shape_para.size() != gombf::kAflwShapeParameters ||
      annotation.exp_para.size() != gombf::kAflwExpressionParameters)
    std::abort();
  return 0;
}
