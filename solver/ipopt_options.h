#pragma once
// The Ipopt options a problem may set in `solver.ipopt`: an allow-list of options that tune the
// algorithm, each with its type and a finite range (numbers, integers) or its values (enumerated
// strings). Nothing that names a file, changes output or takes free text is on it, and neither
// are the options rlc sets itself (max_iter, tol, ...). Problems come from clients of the HTTP
// service: what Ipopt would accept is not enough (it writes files, prints values, and takes any
// string for some options), so rlc checks every option here before Ipopt sees it.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rlc {

struct IpoptOptionRule {
  enum class Type { kNumber, kInteger, kString };
  std::string name;
  Type type = Type::kNumber;
  // Numbers and integers: the closed range [lower, upper], with an open end where *_open is set.
  double lower = 0.0, upper = 0.0;
  bool lower_open = false, upper_open = false;
  std::vector<std::string> values;  // strings: the values accepted
  // Integers: the values accepted when not every one in the range is, and why (in the error).
  std::vector<int> integers;
  std::string why;
};

// Every option a problem may set, by name.
const std::vector<IpoptOptionRule>& IpoptOptionRules();

// Checks `solver.ipopt` (at `pointer`) against the rules: an object whose every key is an allowed
// option with a value of its type in its range. Throws InputError naming the offending option.
void ValidateIpoptOptions(const nlohmann::json& options, const std::string& pointer);

// The rules as the JSON Schema of the `solver.ipopt` object, in the problem schema's dialect
// (ProblemSchema, OpenAPI 3.0: exclusive bounds are flags).
nlohmann::json IpoptOptionsSchema();

}  // namespace rlc
