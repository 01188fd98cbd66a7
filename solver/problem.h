#pragma once
// The problem JSON: model, terrain distribution, LQR weights and the tracking controller. Parsing
// is strict: every field is type- and range-checked, unknown fields are errors, and every error is
// an InputError naming the field by its JSON pointer.
//
//   {"model": {"name": "compass_gait", "parameters": {...}, "input_limits": [lo, hi]},
//    "terrain": {"parameter": "slope", "unit": "deg", "nominal": 5.0,
//                "distribution": {"type": "uniform", "low": 2.0, "high": 8.0}},
//    "lqr": {"Q": [10, 10, 1, 1], "R": [1]},
//    "tracking": {"index": "time"}}

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "models/hybrid_model.h"
#include "solver/terrain.h"

namespace rlc {

enum class TrackingIndex {
  kTime,   // the paper's: reset to the tape time of equal phase at impact, then advance with time
  kPhase,  // the tape point of equal phase at every instant
};
std::string TrackingIndexName(TrackingIndex index);
TrackingIndex ParseTrackingIndex(const std::string& name, const std::string& pointer);

struct LqrWeights {
  Eigen::MatrixXd Q;  // diagonal, from the problem's list
  Eigen::MatrixXd R;
};

struct Problem {
  nlohmann::json source;  // the problem as given, echoed into results
  std::shared_ptr<const HybridModel> model;
  // Terrain values are in the model's SI unit (rad, m); `terrain_unit` is what the user wrote.
  std::string terrain_unit;
  double terrain_nominal = 0.0;
  TerrainDistribution terrain;
  LqrWeights lqr;
  TrackingIndex tracking_index = TrackingIndex::kTime;
  LqrWeights tracking;  // defaults to `lqr`

  // Converts a value in the user's terrain unit to SI and back.
  double TerrainToSi(double value) const;
  double TerrainFromSi(double value) const;
};

Problem ParseProblem(const nlohmann::json& document);

}  // namespace rlc
