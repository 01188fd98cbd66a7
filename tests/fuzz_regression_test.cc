// Every input that was once a fuzzing finding (tests/fuzz/regressions/<target>/, named after what
// it broke) replayed through the same check the fuzz target runs (tests/fuzz/fuzz_targets.cc):
// in the normal suite and, with the sanitizers, in `scripts/test.sh --sanitize`. Specific
// expectations for each finding (the field its error names) are in the suites of the code it
// broke (json_input_test, api_test).

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fuzz/fuzz_targets.h"
#include "service_support.h"

namespace rlc {
namespace {

namespace fs = std::filesystem;

using Check = std::string (*)(const std::string&);
const std::vector<std::pair<std::string, Check>> kTargets = {
    {"problem", &fuzz::CheckProblemText}, {"result", &fuzz::CheckResultText}, {"api", &fuzz::CheckApiRequest}};

// Runs every file of tests/fuzz/<folder>/<target>/ through the target's check; returns how many.
int Replay(const std::string& folder, const std::string& target, Check check) {
  const fs::path dir = fs::path(RLC_SOURCE_DIR) / "tests" / "fuzz" / folder / target;
  if (!fs::exists(dir)) return 0;
  std::vector<fs::path> inputs;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file()) inputs.push_back(entry.path());
  }
  std::sort(inputs.begin(), inputs.end());
  for (const fs::path& input : inputs) {
    SCOPED_TRACE(folder + "/" + target + "/" + input.filename().string());
    try {
      EXPECT_EQ(check(test_support::ReadText(input)), "");
    } catch (const std::exception& e) {
      ADD_FAILURE() << "escaped: " << e.what();
    }
  }
  return static_cast<int>(inputs.size());
}

TEST(FuzzRegressionTest, EveryFormerFindingPassesItsCheck) {
  int n = 0;
  for (const auto& [target, check] : kTargets) n += Replay("regressions", target, check);
  EXPECT_GT(n, 0) << "no regression inputs found";
}

// The seed corpus too: every example and error case keeps passing the checks.
TEST(FuzzRegressionTest, SeedCorpus) {
  for (const auto& [target, check] : kTargets) EXPECT_GT(Replay("corpus", target, check), 10) << target;
}

}  // namespace
}  // namespace rlc
