// The layer order is written once, in ARCHITECTURE.md ("core → io → … → cli"): CMake's GOMBF_LAYERS
// must list the same layers in the same order, and no file of a layer (library, detail, test or
// benchmark) may include a header of a layer above it. Static libraries that link only the layers
// below do not catch that by themselves: every layer sees the whole include tree.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

const std::filesystem::path kSourceDir = GOMBF_SOURCE_DIR;

std::vector<std::string> Split(const std::string& text, const std::string& separator) {
  std::vector<std::string> parts;
  size_t begin = 0;
  while (true) {
    const size_t end = text.find(separator, begin);
    parts.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) return parts;
    begin = end + separator.size();
  }
}

// The first line of ARCHITECTURE.md that starts with "core → ", without the command line at its end.
std::vector<std::string> DocumentedLayerOrder() {
  std::ifstream in(kSourceDir / "ARCHITECTURE.md");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("core → ", 0) != 0) continue;
    std::vector<std::string> layers = Split(line, " → ");
    for (std::string& layer : layers) layer.erase(layer.find_last_not_of(' ') + 1);
    if (!layers.empty() && layers.back() == "cli") layers.pop_back();
    return layers;
  }
  return {};
}

TEST(Layering, ArchitectureDocumentAndCMakeListTheSameOrder) {
  const std::vector<std::string> documented = DocumentedLayerOrder();
  ASSERT_FALSE(documented.empty()) << "no 'core → …' line in " << (kSourceDir / "ARCHITECTURE.md").string();
  EXPECT_EQ(documented, Split(GOMBF_LAYER_ORDER, ","))
      << "ARCHITECTURE.md's layer line and CMakeLists.txt's GOMBF_LAYERS differ";
}

TEST(Layering, NoLayerIncludesAHigherLayer) {
  const std::vector<std::string> order = DocumentedLayerOrder();
  ASSERT_FALSE(order.empty());
  std::map<std::string, size_t> rank;
  for (size_t i = 0; i < order.size(); ++i) rank[order[i]] = i;
  const std::regex include_line(R"(^\s*#\s*include\s*"gombf/([a-z_]+)/)");
  std::vector<std::string> upward;
  size_t files = 0;
  for (const std::string& layer : order) {
    const std::filesystem::path folder = kSourceDir / "src/gombf" / layer;
    ASSERT_TRUE(std::filesystem::is_directory(folder)) << folder.string();
    for (const auto& entry : std::filesystem::recursive_directory_iterator(folder)) {
      const std::string extension = entry.path().extension().string();
      if (!entry.is_regular_file() || (extension != ".h" && extension != ".cc")) continue;
      ++files;
      std::ifstream in(entry.path());
      std::string line;
      for (int number = 1; std::getline(in, line); ++number) {
        std::smatch match;
        if (!std::regex_search(line, match, include_line)) continue;
        const auto included = rank.find(match[1].str());
        if (included == rank.end()) {
          upward.push_back(std::filesystem::relative(entry.path(), kSourceDir).string() + ":" +
                           std::to_string(number) + " includes an unknown layer: " + line);
        } else if (included->second > rank[layer]) {
          upward.push_back(std::filesystem::relative(entry.path(), kSourceDir).string() + ":" +
                           std::to_string(number) + " (" + layer + ") includes " + match[1].str() + ": " + line);
        }
      }
    }
  }
  EXPECT_GT(files, 100u) << "the source tree was not found under " << kSourceDir.string();
  std::ostringstream list;
  for (const std::string& item : upward) list << "\n  " << item;
  EXPECT_TRUE(upward.empty()) << upward.size() << " upward include(s):" << list.str();
}

}  // namespace
