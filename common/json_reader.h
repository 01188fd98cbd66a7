#pragma once
// Strict reading of one JSON object: typed getters that name the field in every error, and a
// Finish() that rejects any key nobody asked for (unknown fields are errors, not silently ignored).

#include <optional>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/input_error.h"

namespace rlc {

class JsonObjectReader {
 public:
  // Throws InputError if `value` is not a JSON object.
  JsonObjectReader(const nlohmann::json& value, std::string pointer);

  const std::string& pointer() const { return pointer_; }
  std::string PointerTo(const std::string& key) const;
  bool Has(const std::string& key) const;

  // Each getter marks the key as read. Numbers must be finite.
  double Number(const std::string& key);
  double Number(const std::string& key, double default_value);
  std::optional<double> OptionalNumber(const std::string& key);
  long long Integer(const std::string& key);
  long long Integer(const std::string& key, long long default_value);
  // An optional integer that must lie in [lo, hi] ("must be an integer in [lo, hi] (got v)").
  long long Integer(const std::string& key, long long default_value, long long lo, long long hi);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& default_value);
  bool Bool(const std::string& key, bool default_value);
  // An array of finite numbers; `size` < 0 accepts any length >= 1.
  std::vector<double> NumberArray(const std::string& key, int size = -1);
  std::optional<std::vector<double>> OptionalNumberArray(const std::string& key, int size = -1);
  // A child value of any type, or nullptr when absent.
  const nlohmann::json* Child(const std::string& key);
  const nlohmann::json& RequiredChild(const std::string& key);

  // Throws InputError naming the first key that no getter read.
  void Finish() const;

 private:
  const nlohmann::json& Lookup(const std::string& key);  // required; marks read

  const nlohmann::json& value_;
  std::string pointer_;
  std::set<std::string> read_;
};

// Free helpers for values that are not object members (array items, whole documents).
double RequireFiniteNumber(const nlohmann::json& value, const std::string& pointer);
long long RequireInteger(const nlohmann::json& value, const std::string& pointer);
std::vector<double> RequireNumberArray(const nlohmann::json& value, const std::string& pointer,
                                       int size = -1);
std::string JsonTypeName(const nlohmann::json& value);
// "3", "2.5": a short rendering of a number for error messages.
std::string FormatNumber(double value);

// A whole decimal integer in [lo, hi] from text (a flag, a query parameter), or nullopt.
std::optional<long long> ParseIntegerText(const std::string& text, long long lo, long long hi);

// Range checks that throw InputError with the bound in the message.
void RequireAbove(double value, double bound, const std::string& pointer);        // value > bound
void RequireAtLeast(double value, double bound, const std::string& pointer);      // value >= bound
void RequireAtMost(double value, double bound, const std::string& pointer);       // value <= bound
void RequireBelow(double value, double bound, const std::string& pointer);        // value < bound

// Parses text as JSON; malformed text becomes an InputError at "" with the parser's position.
// Duplicate keys are rejected (nlohmann keeps the last silently otherwise), and so are documents
// nested deeper than kMaxJsonDepth (a result nests 5 levels, a warm start's problem 7).
constexpr int kMaxJsonDepth = 64;
nlohmann::json ParseJsonText(const std::string& text);

}  // namespace rlc
