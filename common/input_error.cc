#include "common/input_error.h"

namespace rlc {
namespace {
std::string Compose(const std::string& pointer, const std::string& detail) {
  return (pointer.empty() ? std::string("the document") : pointer) + " " + detail;
}
}  // namespace

InputError::InputError(std::string pointer, std::string detail)
    : std::runtime_error(Compose(pointer, detail)),
      pointer_(std::move(pointer)),
      detail_(std::move(detail)) {}

std::string EscapePointerToken(const std::string& key) {
  std::string out;
  out.reserve(key.size());
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace rlc
