#pragma once
// Plot-ready phase-portrait data of a solve result (the paper's Fig. 9): per coordinate and its
// rate, the nominal tape (densely interpolated), the part of it that may hit the ground, the
// pre-impact points, the post-impact points and the knots they project onto; and the control
// against time.

#include <nlohmann/json.hpp>

namespace rlc {

// Throws InputError when `result` is not a result.
nlohmann::json PhaseData(const nlohmann::json& result, int points_per_interval = 8);

}  // namespace rlc
