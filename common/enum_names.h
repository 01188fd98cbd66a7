#pragma once
// An option's values and their names in JSON, declared once per enum, beside it: the parser reads
// a name with ParseName, results and requests write one with Name, a schema's "enum" lists Names.
// Each enum E declares a constexpr JsonNames(E) (found by argument-dependent lookup) returning
// its {value, name} pairs in the order errors and schemas list them:
//
//   enum class Hessian { kExact, kLimitedMemory };
//   constexpr auto JsonNames(Hessian) {
//     return std::to_array<std::pair<Hessian, const char*>>({{Hessian::kExact, "exact"}, ...});
//   }

#include <array>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/input_error.h"

namespace rlc {

template <typename E>
std::string Name(E value) {
  for (const auto& [v, name] : JsonNames(E{})) {
    if (v == value) return name;
  }
  throw std::logic_error("an enum value without a name");
}

template <typename E>
std::vector<std::string> Names() {
  std::vector<std::string> out;
  for (const auto& entry : JsonNames(E{})) out.push_back(entry.second);
  return out;
}

// The value named `name`; else an InputError at `pointer`: must be "a" or "b" (got "c"), or,
// for more than two, must be one of a, b, c (got "d").
template <typename E>
E ParseName(const std::string& name, const std::string& pointer) {
  for (const auto& [v, n] : JsonNames(E{})) {
    if (n == name) return v;
  }
  const std::vector<std::string> names = Names<E>();
  std::string known;
  if (names.size() == 2) {
    known = "\"" + names[0] + "\" or \"" + names[1] + "\"";
  } else {
    known = "one of ";
    for (std::size_t i = 0; i < names.size(); ++i) known += (i ? ", " : "") + names[i];
  }
  throw InputError(pointer, "must be " + known + " (got \"" + name + "\")");
}

}  // namespace rlc
