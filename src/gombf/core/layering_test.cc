// The layer order is written once, in ARCHITECTURE.md ("core → geometry → … → cli"): CMake's GOMBF_LAYERS
// must list the same layers in the same order, and no file of a layer (library, detail, test or
// benchmark) may include a header of a layer above it. Static libraries that link only the layers
// below do not catch that by themselves: every layer sees the whole include tree. Likewise the
// libraries each layer links (gombf_layer_libraries in CMakeLists.txt) must be the ones its files
// include: every library's headers sit in one system folder, so a missing or surplus entry would
// build anyway.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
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
          upward.push_back(std::filesystem::relative(entry.path(), kSourceDir).string() + ":" + std::to_string(number) +
                           " includes an unknown layer: " + line);
        } else if (included->second > rank[layer]) {
          upward.push_back(std::filesystem::relative(entry.path(), kSourceDir).string() + ":" + std::to_string(number) +
                           " (" + layer + ") includes " + match[1].str() + ": " + line);
        }
      }
    }
  }
  EXPECT_GT(files, 100u) << "the source tree was not found under " << kSourceDir.string();
  std::ostringstream list;
  for (const std::string& item : upward) list << "\n  " << item;
  EXPECT_TRUE(upward.empty()) << upward.size() << " upward include(s):" << list.str();
}

// Which header (or header folder) belongs to which CMake target. A library added to the build needs a
// line here as well as its row entries.
const std::vector<std::pair<std::string, std::string>> kLibraryHeaders = {{"Eigen/", "Eigen3::Eigen"},
                                                                          {"dlib/", "dlib::dlib"},
                                                                          {"nlohmann/", "nlohmann_json::nlohmann_json"},
                                                                          {"spdlog/", "spdlog::spdlog"},
                                                                          {"fmt/", "fmt::fmt"},
                                                                          {"zlib.h", "ZLIB::ZLIB"},
                                                                          {"lzma.h", "PkgConfig::LZMA"},
                                                                          {"matio.h", "PkgConfig::MATIO"},
                                                                          {"omp.h", "OpenMP::OpenMP_CXX"},
                                                                          {"libdeflate.h", "PkgConfig::DEFLATE"}};

// The CMake target of a library an include line names ("" for none of those the table covers).
std::string LibraryOfInclude(const std::string& header) {
  if (header.rfind("opencv2/", 0) == 0) {
    const std::string module = header.substr(8, header.find_first_of("./", 8) - 8);
    return "opencv_" + module;
  }
  for (const auto& [prefix, library] : kLibraryHeaders)
    if (header.rfind(prefix, 0) == 0) return library;
  return "";
}

bool IsKnownLibrary(const std::string& library) {
  if (library.rfind("opencv_", 0) == 0) return true;
  for (const auto& entry : kLibraryHeaders)
    if (entry.second == library) return true;
  return false;
}

// The libraries the files include (and OpenMP for a "#pragma omp").
std::set<std::string> LibrariesIncluded(const std::vector<std::filesystem::path>& files) {
  const std::regex include_line(R"(^\s*#\s*include\s*<([^>]+)>)");
  const std::regex omp_pragma(R"(^\s*#\s*pragma\s+omp\b)");
  std::set<std::string> libraries;
  for (const auto& file : files) {
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) {
      std::smatch match;
      if (std::regex_search(line, match, include_line)) {
        const std::string library = LibraryOfInclude(match[1].str());
        if (!library.empty()) libraries.insert(library);
      } else if (std::regex_search(line, omp_pragma)) {
        libraries.insert("OpenMP::OpenMP_CXX");
      }
    }
  }
  return libraries;
}

std::string Joined(const std::set<std::string>& items) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : " ") + item;
  return text.empty() ? "(none)" : text;
}

TEST(Layering, EachLayerLinksTheLibrariesItsFilesInclude) {
  // The rows of CMakeLists.txt: gombf_layer_libraries(<layer> PUBLIC … PRIVATE … TESTS …), over lines.
  std::ifstream in(kSourceDir / "CMakeLists.txt");
  std::stringstream text;
  text << in.rdbuf();
  const std::string cmake = text.str();
  struct Row {
    std::set<std::string> public_libraries, private_libraries, test_libraries;
  };
  std::map<std::string, Row> rows;
  const std::regex row_call(R"(\ngombf_layer_libraries\(([a-z_]+)([^)]*)\))");
  for (auto it = std::sregex_iterator(cmake.begin(), cmake.end(), row_call); it != std::sregex_iterator(); ++it) {
    Row& row = rows[(*it)[1].str()];
    std::set<std::string>* section = nullptr;
    std::istringstream words((*it)[2].str());
    for (std::string word; words >> word;) {
      if (word == "PUBLIC")
        section = &row.public_libraries;
      else if (word == "PRIVATE")
        section = &row.private_libraries;
      else if (word == "TESTS")
        section = &row.test_libraries;
      else if (section)
        section->insert(word);
    }
  }
  const std::vector<std::string> order = DocumentedLayerOrder();
  ASSERT_FALSE(order.empty());
  for (const std::string& layer : order) {
    ASSERT_TRUE(rows.count(layer)) << "CMakeLists.txt has no gombf_layer_libraries(" << layer << " …) row";
    std::vector<std::filesystem::path> headers, sources, tests;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(kSourceDir / "src/gombf" / layer)) {
      const std::string name = entry.path().filename().string();
      if (!entry.is_regular_file()) continue;
      if (name.ends_with("_test.cc"))
        tests.push_back(entry.path());
      else if (name.ends_with(".h"))
        headers.push_back(entry.path());
      else if (name.ends_with(".cc") && !name.ends_with("_bench.cc"))
        sources.push_back(entry.path());
    }
    // Public: what the headers include; core also makes OpenMP public (its headers bring Eigen, which
    // compiles differently with -fopenmp). Private: what only the .cc files add. Tests: what only the
    // tests add beyond both.
    std::set<std::string> expected_public = LibrariesIncluded(headers);
    if (layer == "core") expected_public.insert("OpenMP::OpenMP_CXX");
    std::set<std::string> expected_private, expected_tests;
    for (const std::string& library : LibrariesIncluded(sources))
      if (!expected_public.count(library)) expected_private.insert(library);
    for (const std::string& library : LibrariesIncluded(tests))
      if (!expected_public.count(library) && !expected_private.count(library)) expected_tests.insert(library);
    const Row& row = rows[layer];
    for (const auto* libraries : {&row.public_libraries, &row.private_libraries, &row.test_libraries})
      for (const std::string& library : *libraries)
        EXPECT_TRUE(IsKnownLibrary(library)) << layer << "'s row names " << library
                                             << ", whose headers kLibraryHeaders (core/layering_test.cc) does not know";
    EXPECT_EQ(Joined(row.public_libraries), Joined(expected_public)) << layer << ": PUBLIC (what its headers include)";
    EXPECT_EQ(Joined(row.private_libraries), Joined(expected_private))
        << layer << ": PRIVATE (what only its .cc files include)";
    // Tests may also lean on what the layers below export; the row lists at least what they add.
    for (const std::string& library : expected_tests)
      EXPECT_TRUE(row.test_libraries.count(library)) << layer << ": its tests include " << library << ", not in TESTS";
  }
}

}  // namespace
