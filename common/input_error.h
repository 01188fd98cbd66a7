#pragma once
// The one exception type for bad user input. It names the offending field by its JSON pointer
// (RFC 6901) so that the CLI, the HTTP layer (RFC 9457 problem+json) and the viewer can all point
// at it.

#include <stdexcept>
#include <string>

namespace rlc {

class InputError : public std::runtime_error {
 public:
  // `pointer` is the JSON pointer of the field ("" for the document itself); `detail` reads on
  // from it, e.g. InputError("/terrain/distribution/low", "must be < high (got 9 >= 8)").
  InputError(std::string pointer, std::string detail);

  const std::string& pointer() const { return pointer_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string pointer_;
  std::string detail_;
};

// Escapes one key for use in a JSON pointer ('~' -> "~0", '/' -> "~1").
std::string EscapePointerToken(const std::string& key);

}  // namespace rlc
