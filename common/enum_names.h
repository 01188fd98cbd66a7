#pragma once
// An option's values and their names in JSON, declared once per enum: the parser reads a name
// with ParseName, results and requests write one with Name, a schema's "enum" lists Names. An
// enum takes part by specialising NamesOf in its own header and defining it beside its code:
//
//   enum class Hessian { kExact, kLimitedMemory };
//   template <> const EnumNames<Hessian>& NamesOf<Hessian>();  // {{kExact, "exact"}, ...}

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/input_error.h"

namespace rlc {

template <typename E>
using EnumNames = std::vector<std::pair<E, std::string>>;

// Every value of E with its name, in the order errors and schemas list them.
template <typename E>
const EnumNames<E>& NamesOf();

template <typename E>
const std::string& Name(E value) {
  for (const auto& [v, name] : NamesOf<E>()) {
    if (v == value) return name;
  }
  throw std::logic_error("an enum value without a name");
}

template <typename E>
std::vector<std::string> Names() {
  std::vector<std::string> out;
  for (const auto& entry : NamesOf<E>()) out.push_back(entry.second);
  return out;
}

// The value named `name`; else an InputError at `pointer`: must be "a" or "b" (got "c"), or,
// for more than two, must be one of a, b, c (got "d").
template <typename E>
E ParseName(const std::string& name, const std::string& pointer) {
  const EnumNames<E>& names = NamesOf<E>();
  for (const auto& [v, n] : names) {
    if (n == name) return v;
  }
  std::string known;
  if (names.size() == 2) {
    known = "\"" + names[0].second + "\" or \"" + names[1].second + "\"";
  } else {
    known = "one of ";
    for (std::size_t i = 0; i < names.size(); ++i) known += (i ? ", " : "") + names[i].second;
  }
  throw InputError(pointer, "must be " + known + " (got \"" + name + "\")");
}

}  // namespace rlc
