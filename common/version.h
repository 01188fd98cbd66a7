#pragma once
// The rlc version (CMakeLists.txt's project version) and the source commit it was built from,
// recorded in every result (and every job's log) so that a result says what computed it.

#include <nlohmann/json.hpp>

namespace rlc {

const char* RlcVersion();
// git's HEAD at build time; without a git checkout the RLC_SOURCE_COMMIT build environment
// variable, else "unknown" (cmake/rlc_version.cmake).
const char* RlcSourceCommit();
// Whether tracked files differed from that commit.
bool RlcSourceDirty();

// {"version": ..., "commit": ..., "dirty": ...}
inline nlohmann::json RlcBuildJson() {
  return {{"version", RlcVersion()}, {"commit", RlcSourceCommit()}, {"dirty", RlcSourceDirty()}};
}

}  // namespace rlc
