#pragma once
// The problem JSON: model, terrain distribution, LQR weights and the tracking controller. Parsing
// is strict: every field is type- and range-checked, unknown fields are errors, and every error is
// an InputError naming the field by its JSON pointer.
//
//   {"model": {"name": "compass_gait", "parameters": {...}, "input_limits": [lo, hi]},
//    "terrain": {"parameter": "slope", "unit": "deg", "nominal": 5.0,
//                "distribution": {"type": "uniform", "low": 2.0, "high": 8.0}},
//    "lqr": {"Q": [10, 10, 1, 1], "R": [1], "discount": 1.0},
//    "tracking": {"index": "time"},
//    "objective": "expected_cost_to_go",
//    "transcription": {"knots": 34, "clearance_margin": 0.0, "max_duration_ratio": 1.2},
//    "initial_guess": {"type": "passive"},
//    "solver": {"max_iterations": 3000, "tolerance": 1e-6, "max_cpu_seconds": 600}}
// with "terrain" also holding "samples": {"count": 5, "rule": "equally_spaced"}.

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "common/enum_names.h"
#include "models/hybrid_model.h"
#include "solver/periodic_lqr.h"
#include "solver/terrain.h"

namespace rlc {

enum class TrackingIndex {
  kTime,   // the paper's: reset to the tape time of equal phase at impact, then advance with time
  kPhase,  // the tape point of equal phase at every instant
};
constexpr auto JsonNames(TrackingIndex) {
  using enum TrackingIndex;
  return std::to_array<std::pair<TrackingIndex, const char*>>({{kTime, "time"}, {kPhase, "phase"}});
}
TrackingIndex ParseTrackingIndex(const std::string& name, const std::string& pointer);

// Each option enum's JSON names are declared beside it (common/enum_names.h).
enum class Objective { kExpectedCostToGo, kEffort, kWorstCaseCostToGo };
constexpr auto JsonNames(Objective) {
  using enum Objective;
  return std::to_array<std::pair<Objective, const char*>>(
      {{kExpectedCostToGo, "expected_cost_to_go"}, {kEffort, "effort"}, {kWorstCaseCostToGo, "worst_case_cost_to_go"}});
}

// kFree: every interval has its own duration; kUniformBody: the intervals between the last
// projected knot and the first pre-impact knot share one (no freedom to move knots along the
// cycle, which leaves objectives that do not care, like effort, without flat directions).
enum class Durations { kFree, kUniformBody };
constexpr auto JsonNames(Durations) {
  using enum Durations;
  return std::to_array<std::pair<Durations, const char*>>({{kFree, "free"}, {kUniformBody, "uniform_body"}});
}

struct TranscriptionOptions {
  int knots = 34;                   // N intervals, knots 0..N
  bool clearance = true;            // enforce eq. (6): no sample's guard reached before its impact
  double clearance_margin = 0.0;    // in guard (terrain) units, in mid-swing (DESIGN section 3)
  double max_duration_ratio = 1.2;  // neighbouring intervals (looser lets the optimiser exploit the Riccati defects' error)
  double min_duration = 1e-3;       // s
  double max_duration = 0.06;       // s (long intervals let the optimiser exploit the Riccati defects' error)
  double min_phase_advance = 1e-4;  // per interval, keeps the phase coordinate monotonic
  Durations durations = Durations::kFree;
  // State components (indices) of the nominal post-impact knot p0 held at the initial guess's
  // values: the SLIP's apex is pinned this way (y and ydot after lift-off fix its height; the speed
  // then follows) so that its law compares with the deadbeat law of
  // that apex (the runner's energy is otherwise free, and the optimiser would change the gait).
  std::vector<int> pinned_states;
  // The nominal tape's input stays within (1 - input_headroom) of the model's input limits, so
  // that the tracking controller, clipped at the limits themselves, keeps room for feedback.
  double input_headroom = 0.0;
  // Mesh refinement: knot counts solved first, increasing and below `knots`, each solution starting
  // the next mesh (the problem's own initial guess starts the first). From the passive guess the
  // iterations grow fast with N; from a coarse solution they stay few (BENCHMARKS.md, "Mesh
  // refinement").
  std::vector<int> mesh_refinement;
};

// How Ipopt gets the Hessian of the Lagrangian: exactly (the model's third derivatives enter
// through the Riccati constraints), or by its limited-memory quasi-Newton approximation.
enum class Hessian { kExact, kLimitedMemory };
constexpr auto JsonNames(Hessian) {
  using enum Hessian;
  return std::to_array<std::pair<Hessian, const char*>>(
      {{kExact, "exact"}, {kLimitedMemory, "limited_memory"}});
}

struct SolverSettings {
  Hessian hessian = Hessian::kExact;
  int max_iterations = 3000;
  double tolerance = 1e-6;
  double max_cpu_seconds = 600.0;
  // Expert pass-through of Ipopt options by name ("mu_strategy": "adaptive"); numbers that are
  // integers are set as integer options.
  nlohmann::json ipopt = nlohmann::json::object();
};

struct SampleSettings {
  int count = 5;
  SampleRule rule = SampleRule::kEquallySpaced;
};

// Where the program starts: the passive cycle, a previous result (a warm start), or the nominal
// stage's periodic gait for robots without a passive one (solver/nominal_gait.h).
enum class InitialGuessType { kPassive, kResult, kNominalGait };
constexpr auto JsonNames(InitialGuessType) {
  using enum InitialGuessType;
  return std::to_array<std::pair<InitialGuessType, const char*>>(
      {{kPassive, "passive"}, {kResult, "result"}, {kNominalGait, "nominal_gait"}});
}

struct NominalGaitSettings {
  Eigen::VectorXd pre_impact_posture;  // the coordinates (the state's first half) at the impact
  double step_duration = 0.0;          // s
  int knots = 24;                      // the stage's intervals
  int max_iterations = 1000;
  // The swing foot above the ground from the step's start (robots with knees), or only once the
  // guard is armed (straight legs, which scuff mid-step).
  bool clearance_from_lift_off = true;
};

struct InitialGuessSettings {
  InitialGuessType type = InitialGuessType::kPassive;
  nlohmann::json result;  // the previous result, for kResult
  NominalGaitSettings nominal;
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
  // The tracking controller's feedback through the impact as well (TrackingController): for an
  // input that acts only there, as the SLIP's angle of attack.
  bool impact_feedback = false;

  Objective objective = Objective::kExpectedCostToGo;
  TranscriptionOptions transcription;
  SampleSettings samples;
  SolverSettings solver;
  InitialGuessSettings initial_guess;

  // Converts a value in the user's terrain unit to SI and back.
  double TerrainToSi(double value) const;
  double TerrainFromSi(double value) const;
};

// Limits that keep one solve within a worker's means (the HTTP layer may lower them further).
constexpr int kMaxKnots = 400;
constexpr std::size_t kMaxCoarserMeshes = 8;  // transcription.mesh_refinement
constexpr int kMaxSamples = 25;

Problem ParseProblem(const nlohmann::json& document);

// The problem JSON's JSON Schema (OpenAPI 3.0 dialect: exclusive bounds are booleans), for the
// API document, GET /api/v1/schemas/problem and the viewer. ParseProblem stays the authority: it
// also checks what relates fields, which a schema cannot say.
nlohmann::json ProblemSchema();

}  // namespace rlc
