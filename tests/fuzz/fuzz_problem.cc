// libFuzzer target: problem JSON text (ParseJsonText, ParseProblem, the sample layout).
// The check is in fuzz_targets.cc; a finding (a returned description, an exception other than
// InputError, a sanitizer report) aborts, and libFuzzer keeps the input.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string finding = rlc::fuzz::CheckProblemText(std::string(reinterpret_cast<const char*>(data), size));
  if (!finding.empty()) {
    std::fprintf(stderr, "finding: %s\n", finding.c_str());
    std::abort();
  }
  return 0;
}
