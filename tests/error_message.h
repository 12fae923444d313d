// The message of the gombf::Error an action throws, or "(no error)": lets tests assert the exact
// text a user would see.
#pragma once

#include <functional>
#include <string>

#include "gombf/core/error.h"

namespace gombf::testing {

inline std::string ErrorMessageOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace gombf::testing
