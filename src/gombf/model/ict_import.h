// Import of the ICT-FaceKit light model (github.com/ICT-VGL/ICT-FaceKit, MIT) into a FaceModel.
// Reads FaceXModel/*.obj or *.obj.xz: generic_neutral_mesh, identity000..099, the expressions named in
// vertex_indices.json (ARKit names), and the 68 landmark vertex ids from vertex_indices.json.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "gombf/model/face_model.h"

namespace gombf {

struct IctImportOptions {
  // ICT geometry names to keep (see the ICT README's table). The face area is always kept.
  std::vector<std::string> parts = {"Face",  "Mouth socket", "Gums and tongue",
                                    "Teeth", "Eyeball left", "Eyeball right"};
  int max_identities = 100;  // use the first N identity shapes
  int threads = 0;           // 0: all cores
  void Validate() const;
};

// `dir` is the ICT-FaceKit root (holding FaceXModel/) or FaceXModel itself.
FaceModel ImportIctModel(const std::filesystem::path& dir, const IctImportOptions& options = {});

}  // namespace gombf
