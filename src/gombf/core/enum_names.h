// One enum ↔ name mechanism: an enum lists its names once, in a table, and both directions (the name of a
// value for files, logs and reports; the value of a name for options and files) come from it.
//
//   inline constexpr std::array<EnumName<LeafPrecision>, 3> kLeafPrecisionNames{{
//       {LeafPrecision::kFloat32, "float32"}, {LeafPrecision::kInt16, "int16"}, {LeafPrecision::kInt8, "int8"}}};
//   NameOf(kLeafPrecisionNames, LeafPrecision::kInt8)            -> "int8"
//   ValueNamed(kLeafPrecisionNames, "fp16", "leaf precision")    -> fails: unknown leaf precision 'fp16'
//                                                                   (expected float32, int16 or int8)
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>

#include "gombf/core/error.h"

namespace gombf {

template <typename Enum>
struct EnumName {
  Enum value;
  std::string_view name;
};

// "a, b or c": a table's names, for messages.
template <typename Enum, size_t N>
std::string EnumNameList(const std::array<EnumName<Enum>, N>& table) {
  std::string list;
  for (size_t i = 0; i < N; ++i) {
    if (i > 0) list += i + 1 == N ? " or " : ", ";
    list += table[i].name;
  }
  return list;
}

// The name of `value`; "unknown" for a value the table does not list (e.g. a cast from a corrupt byte).
template <typename Enum, size_t N>
constexpr std::string_view NameOf(const std::array<EnumName<Enum>, N>& table, Enum value) {
  for (const EnumName<Enum>& entry : table)
    if (entry.value == value) return entry.name;
  return "unknown";
}

// The value called `name`; fails with "unknown WHAT 'NAME' (expected a, b or c)".
template <typename Enum, size_t N>
Enum ValueNamed(const std::array<EnumName<Enum>, N>& table, std::string_view name, std::string_view what) {
  for (const EnumName<Enum>& entry : table)
    if (entry.name == name) return entry.value;
  Fail("unknown {} '{}' (expected {})", what, name, EnumNameList(table));
}

}  // namespace gombf
