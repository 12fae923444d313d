// The face model for benchmarks: read once from $GOMBF_MODEL (a .gfm file). Benchmarks that need it
// call SharedBenchModel and skip with the returned reason when it is unset or unreadable.
#pragma once

#include <cstdlib>
#include <exception>
#include <memory>
#include <string>

#include "gombf/model/face_model.h"
#include "gombf/model/landmark_basis.h"
#include "gombf/model/model_file.h"

namespace gombf::testing {

struct BenchModel {
  std::unique_ptr<FaceModel> model;
  std::unique_ptr<LandmarkBasis> basis;
};

// nullptr (with the reason in `why`) when $GOMBF_MODEL is unset or cannot be read.
inline const BenchModel* SharedBenchModel(std::string& why) {
  static std::unique_ptr<BenchModel> loaded;
  static std::string reason;
  static bool tried = false;
  if (!tried) {
    tried = true;
    const char* path = std::getenv("GOMBF_MODEL");
    if (!path) {
      reason = "skipped: $GOMBF_MODEL is not set (point it at a .gfm, e.g. from `gombf model import-ict`)";
    } else {
      try {
        auto bench = std::make_unique<BenchModel>();
        bench->model = std::make_unique<FaceModel>(ReadFaceModel(path));
        bench->basis = std::make_unique<LandmarkBasis>(*bench->model);
        loaded = std::move(bench);
      } catch (const std::exception& e) {
        reason = std::string("skipped: ") + e.what();
      }
    }
  }
  why = reason;
  return loaded.get();
}

}  // namespace gombf::testing
