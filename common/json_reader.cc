#include "common/json_reader.h"

#include <cmath>
#include <cstdio>
#include <vector>

namespace rlc {

using nlohmann::json;

std::string JsonTypeName(const json& value) {
  if (value.is_number()) return "number";
  return value.type_name();
}

std::string FormatNumber(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

double RequireFiniteNumber(const json& value, const std::string& pointer) {
  if (!value.is_number()) {
    throw InputError(pointer, "must be a number (got " + JsonTypeName(value) + ")");
  }
  const double x = value.get<double>();
  if (!std::isfinite(x)) throw InputError(pointer, "must be a finite number");
  return x;
}

long long RequireInteger(const json& value, const std::string& pointer) {
  if (value.is_number_integer()) {
    if (value.is_number_unsigned() && value.get<unsigned long long>() > 1000000000000ULL) {
      throw InputError(pointer, "is too large");
    }
    return value.get<long long>();
  }
  if (value.is_number_float()) {
    const double x = value.get<double>();
    if (std::isfinite(x) && std::floor(x) == x && std::fabs(x) < 1e12) {
      return static_cast<long long>(x);
    }
  }
  // A number shows its value (2.5), anything else its type.
  throw InputError(pointer, "must be an integer (got " +
                                (value.is_number() ? FormatNumber(value.get<double>()) : JsonTypeName(value)) + ")");
}

std::vector<double> RequireNumberArray(const json& value, const std::string& pointer, int size) {
  if (!value.is_array()) {
    throw InputError(pointer, "must be an array of numbers (got " + JsonTypeName(value) + ")");
  }
  if (size >= 0 && static_cast<int>(value.size()) != size) {
    throw InputError(pointer, "must have " + std::to_string(size) + " entries (got " +
                                  std::to_string(value.size()) + ")");
  }
  if (size < 0 && value.empty()) throw InputError(pointer, "must not be empty");
  std::vector<double> out;
  out.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    out.push_back(RequireFiniteNumber(value[i], pointer + "/" + std::to_string(i)));
  }
  return out;
}

std::optional<long long> ParseIntegerText(const std::string& text, long long lo, long long hi) {
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (text.empty() || used != text.size() || v < lo || v > hi) return std::nullopt;
  return v;
}

void RequireAbove(double value, double bound, const std::string& pointer) {
  if (!(value > bound)) {
    throw InputError(pointer, "must be > " + FormatNumber(bound) + " (got " + FormatNumber(value) + ")");
  }
}
void RequireAtLeast(double value, double bound, const std::string& pointer) {
  if (!(value >= bound)) {
    throw InputError(pointer, "must be >= " + FormatNumber(bound) + " (got " + FormatNumber(value) + ")");
  }
}
void RequireAtMost(double value, double bound, const std::string& pointer) {
  if (!(value <= bound)) {
    throw InputError(pointer, "must be <= " + FormatNumber(bound) + " (got " + FormatNumber(value) + ")");
  }
}
void RequireBelow(double value, double bound, const std::string& pointer) {
  if (!(value < bound)) {
    throw InputError(pointer, "must be < " + FormatNumber(bound) + " (got " + FormatNumber(value) + ")");
  }
}

JsonObjectReader::JsonObjectReader(const json& value, std::string pointer)
    : value_(value), pointer_(std::move(pointer)) {
  if (!value_.is_object()) {
    throw InputError(pointer_, "must be an object (got " + JsonTypeName(value_) + ")");
  }
}

std::string JsonObjectReader::PointerTo(const std::string& key) const {
  return pointer_ + "/" + EscapePointerToken(key);
}

bool JsonObjectReader::Has(const std::string& key) const { return value_.contains(key); }

const json& JsonObjectReader::Lookup(const std::string& key) {
  read_.insert(key);
  const auto it = value_.find(key);
  if (it == value_.end()) throw InputError(PointerTo(key), "is required");
  return *it;
}

const json* JsonObjectReader::Child(const std::string& key) {
  read_.insert(key);
  const auto it = value_.find(key);
  return it == value_.end() ? nullptr : &*it;
}

const json& JsonObjectReader::RequiredChild(const std::string& key) { return Lookup(key); }

double JsonObjectReader::Number(const std::string& key) {
  return RequireFiniteNumber(Lookup(key), PointerTo(key));
}

double JsonObjectReader::Number(const std::string& key, double default_value) {
  const json* child = Child(key);
  return child ? RequireFiniteNumber(*child, PointerTo(key)) : default_value;
}

std::optional<double> JsonObjectReader::OptionalNumber(const std::string& key) {
  const json* child = Child(key);
  if (!child) return std::nullopt;
  return RequireFiniteNumber(*child, PointerTo(key));
}

long long JsonObjectReader::Integer(const std::string& key) {
  return RequireInteger(Lookup(key), PointerTo(key));
}

long long JsonObjectReader::Integer(const std::string& key, long long default_value) {
  const json* child = Child(key);
  return child ? RequireInteger(*child, PointerTo(key)) : default_value;
}

long long JsonObjectReader::Integer(const std::string& key, long long default_value, long long lo,
                                   long long hi) {
  const long long v = Integer(key, default_value);
  if (v < lo || v > hi) {
    throw InputError(PointerTo(key), "must be an integer in [" + std::to_string(lo) + ", " +
                                         std::to_string(hi) + "] (got " + std::to_string(v) + ")");
  }
  return v;
}

std::string JsonObjectReader::String(const std::string& key) {
  const json& child = Lookup(key);
  if (!child.is_string()) {
    throw InputError(PointerTo(key), "must be a string (got " + JsonTypeName(child) + ")");
  }
  return child.get<std::string>();
}

std::string JsonObjectReader::String(const std::string& key, const std::string& default_value) {
  if (!Has(key)) {
    read_.insert(key);
    return default_value;
  }
  return String(key);
}

bool JsonObjectReader::Bool(const std::string& key, bool default_value) {
  const json* child = Child(key);
  if (!child) return default_value;
  if (!child->is_boolean()) {
    throw InputError(PointerTo(key), "must be true or false (got " + JsonTypeName(*child) + ")");
  }
  return child->get<bool>();
}

std::vector<double> JsonObjectReader::NumberArray(const std::string& key, int size) {
  return RequireNumberArray(Lookup(key), PointerTo(key), size);
}

std::optional<std::vector<double>> JsonObjectReader::OptionalNumberArray(const std::string& key,
                                                                         int size) {
  const json* child = Child(key);
  if (!child) return std::nullopt;
  return RequireNumberArray(*child, PointerTo(key), size);
}

void JsonObjectReader::Finish() const {
  for (const auto& [key, unused] : value_.items()) {
    if (!read_.count(key)) throw InputError(PointerTo(key), "is not a known field");
  }
}

json ParseJsonText(const std::string& text) {
  // Keys seen so far in each open object; a repeated key is an error (RFC 8259 leaves it
  // undefined, and silently keeping the last one hides typos).
  std::vector<std::set<std::string>> open_objects;
  std::string duplicate;
  bool too_deep = false;
  const json::parser_callback_t check_duplicates = [&](int depth, json::parse_event_t event,
                                                       json& parsed) {
    switch (event) {
      case json::parse_event_t::array_start:
        too_deep |= depth >= kMaxJsonDepth;
        break;
      case json::parse_event_t::object_start:
        too_deep |= depth >= kMaxJsonDepth;
        open_objects.emplace_back();
        break;
      case json::parse_event_t::object_end:
        if (!open_objects.empty()) open_objects.pop_back();
        break;
      case json::parse_event_t::key:
        if (!open_objects.empty() && !open_objects.back().insert(parsed.get<std::string>()).second &&
            duplicate.empty()) {
          duplicate = parsed.get<std::string>();
        }
        break;
      default:
        break;
    }
    // Nothing deeper than the limit is kept (the parser itself is iterative, but copying,
    // comparing and printing a json value recurse once per level and would overflow the stack).
    return !too_deep;
  };
  json document;
  try {
    document = json::parse(text, check_duplicates);
  } catch (const json::exception& e) {
    throw InputError("", "is not valid JSON: " + std::string(e.what()));
  }
  if (too_deep) {
    throw InputError("", "nests arrays and objects deeper than " + std::to_string(kMaxJsonDepth) + " levels");
  }
  if (!duplicate.empty()) throw InputError("", "has a duplicate key \"" + duplicate + "\"");
  return document;
}

}  // namespace rlc
