// Comma-separated option values (--data A.gds,B.gds, --lambda 1,3,10, --kinds gombf,esr).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace gombf::cli {

// The non-empty items of "a, b,,c" → {a, b, c} (spaces and tabs around an item are dropped).
std::vector<std::string> SplitCommaList(std::string_view text);

// "1,3.5,10" → {1, 3.5, 10}. Fails naming `option` and the offending item for anything that is not a
// finite number > 0, an empty item included ("1,,2").
std::vector<double> ParsePositiveNumbers(std::string_view text, std::string_view option);

}  // namespace gombf::cli
