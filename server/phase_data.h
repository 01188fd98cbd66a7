#pragma once
// Plot-ready phase-portrait data of a solve result (the paper's Fig. 9): per coordinate and its
// rate, the nominal tape (densely interpolated), the part of it that may hit the ground, the
// pre-impact points, the post-impact points and the knots they project onto; the control
// against time, every input; and what a figure needs of the model: its state and input names and
// units, and its drawing (HybridModel::DrawingJson, the link geometry the animation draws).

#include <nlohmann/json.hpp>

#include "models/hybrid_model.h"

namespace rlc {

// What a figure needs of a model, in the model's own words: state_names, state_units,
// input_names, input_units, its drawing (HybridModel::DrawingJson) and how the viewer presents it
// (`viewer`: HybridModel::Viewer with its reference laws, solver/reference_law.h's
// ViewerWithLaws). Part of the phase data and of POST /api/v1/models/describe.
nlohmann::json ModelFiguresJson(const HybridModel& model);

// Throws InputError when `result` is not a result.
nlohmann::json PhaseData(const nlohmann::json& result, int points_per_interval = 8);

}  // namespace rlc
