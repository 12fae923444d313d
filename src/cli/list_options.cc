#include "cli/list_options.h"

#include <cmath>
#include <cstdlib>

#include "gombf/core/error.h"

namespace gombf::cli {

namespace {

// Every item of "a,b,,c", empty ones included.
std::vector<std::string> AllItems(std::string_view text) {
  std::vector<std::string> items;
  for (size_t begin = 0; begin <= text.size();) {
    const size_t comma = std::min(text.find(',', begin), text.size());
    items.emplace_back(text.substr(begin, comma - begin));
    begin = comma + 1;
  }
  return items;
}

}  // namespace

std::vector<std::string> SplitCommaList(std::string_view text) {
  std::vector<std::string> items;
  for (const std::string& item : AllItems(text)) {
    const size_t first = item.find_first_not_of(" \t");
    if (first != std::string::npos) items.push_back(item.substr(first, item.find_last_not_of(" \t") - first + 1));
  }
  return items;
}

std::vector<double> ParsePositiveNumbers(std::string_view text, std::string_view option) {
  std::vector<double> values;
  for (const std::string& item : AllItems(text)) {
    char* end = nullptr;
    const double value = std::strtod(item.c_str(), &end);
    GOMBF_CHECK(!item.empty() && *end == '\0' && std::isfinite(value) && value > 0,
                "{}: '{}' is not a positive number (in \"{}\")", option, item, text);
    values.push_back(value);
  }
  return values;
}

}  // namespace gombf::cli
