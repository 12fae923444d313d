#include "model_fixture.h"

#include <cstdlib>
#include <memory>
#include <mutex>

#include "gombf/model/ict_import.h"
#include "gombf/model/model_file.h"

namespace gombf::testing {

namespace {
std::filesystem::path IctDir() { return SharedDir() / "data" / "ict-facekit"; }

struct Loaded {
  std::unique_ptr<FaceModel> model;
  std::unique_ptr<LandmarkBasis> basis;
};

Loaded& Load() {
  static Loaded loaded;
  static std::once_flag once;
  std::call_once(once, [] {
    std::filesystem::path file;
    if (const char* env = std::getenv("GOMBF_MODEL"); env && std::filesystem::exists(env)) {
      file = env;
    } else if (std::filesystem::exists(IctDir())) {
      file = std::filesystem::path(GOMBF_BINARY_DIR) / "test-ict-face-model.gfm";
      // Re-import when the model layer was rebuilt after the cache was written (importer changes).
      const auto model_library = std::filesystem::path(GOMBF_BINARY_DIR) / "libgombf_model.a";
      const bool stale = std::filesystem::exists(file) && std::filesystem::exists(model_library) &&
                         std::filesystem::last_write_time(file) < std::filesystem::last_write_time(model_library);
      if (!std::filesystem::exists(file) || stale) WriteFaceModel(file, ImportIctModel(IctDir()));
    } else {
      return;
    }
    loaded.model = std::make_unique<FaceModel>(ReadFaceModel(file));
    loaded.basis = std::make_unique<LandmarkBasis>(*loaded.model);
  });
  return loaded;
}
}  // namespace

const FaceModel* TestFaceModel() { return Load().model.get(); }
const LandmarkBasis* TestLandmarkBasis() { return Load().basis.get(); }
std::string TestFaceModelUnavailableReason() {
  return "missing " + IctDir().string() + " and $GOMBF_MODEL is not set (no face model on this machine)";
}

}  // namespace gombf::testing
