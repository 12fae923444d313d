// ICT's 53 expression names as the ARKit table lists them (model/arkit_blendshapes.h), for tests that
// need a model, a result or a stream with ICT's names (a model may list them in any order).
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "gombf/model/arkit_blendshapes.h"

namespace gombf::testing {

inline std::vector<std::string> IctNamesInArkitTableOrder() {
  std::vector<std::string> names;
  for (const ArkitSource& row : ArkitSourceTable())
    for (int k = 0; k < row.count; ++k) names.emplace_back(row.model_names[k]);
  return names;
}

// The position of `name` in IctNamesInArkitTableOrder() (its size when absent).
inline int IctIndexInArkitTableOrder(const std::string& name) {
  const std::vector<std::string> names = IctNamesInArkitTableOrder();
  return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
}

}  // namespace gombf::testing
