// Where gombf keeps what it derives from installed files to start faster (the decoded dlib models):
// $GOMBF_CACHE_DIR, else $XDG_CACHE_HOME/gombf, else ~/.cache/gombf (as scripts/common.sh); empty when
// none of them is set (then nothing is cached).
#pragma once

#include <filesystem>

namespace gombf::detail {

std::filesystem::path GombfCacheDirectory();

}  // namespace gombf::detail
