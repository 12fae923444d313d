#include "gombf/core/enum_names.h"

#include <gtest/gtest.h>

#include "error_message.h"

namespace gombf {
namespace {

using testing::ErrorMessageOf;

enum class Colour { kRed, kGreen, kBlue, kUnlisted };
constexpr std::array<EnumName<Colour>, 3> kColourNames{
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}}};

TEST(EnumNames, BothDirectionsComeFromTheTable) {
  for (const EnumName<Colour>& entry : kColourNames) {
    EXPECT_EQ(NameOf(kColourNames, entry.value), entry.name);
    EXPECT_EQ(ValueNamed(kColourNames, entry.name, "colour"), entry.value);
  }
  static_assert(NameOf(kColourNames, Colour::kGreen) == "green");
  EXPECT_EQ(NameOf(kColourNames, Colour::kUnlisted), "unknown");
  EXPECT_EQ(EnumNameList(kColourNames), "red, green or blue");
  EXPECT_EQ(ErrorMessageOf([] { ValueNamed(kColourNames, "Red", "colour"); }),
            "unknown colour 'Red' (expected red, green or blue)");
}

}  // namespace
}  // namespace gombf
