// libFuzzer target: one HTTP request through Api::Handle over an in-memory store.
// The check is in fuzz_targets.cc; a finding (a returned description, an exception other than
// InputError, a sanitizer report) aborts, and libFuzzer keeps the input.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string finding = rlc::fuzz::CheckApiRequest(std::string(reinterpret_cast<const char*>(data), size));
  if (!finding.empty()) {
    std::fprintf(stderr, "finding: %s\n", finding.c_str());
    std::abort();
  }
  return 0;
}
