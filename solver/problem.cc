#include "solver/problem.h"

#include <algorithm>
#include <numbers>

#include "common/json_reader.h"
#include "models/registry.h"

namespace rlc {
namespace {

double UnitScale(const std::string& unit) { return unit == "deg" ? std::numbers::pi / 180.0 : 1.0; }

LqrWeights ParseWeights(JsonObjectReader& reader, const HybridModel& model) {
  LqrWeights w;
  const std::vector<double> q = reader.NumberArray("Q", model.num_states());
  const std::vector<double> r = reader.NumberArray("R", model.num_inputs());
  for (std::size_t i = 0; i < q.size(); ++i) {
    RequireAtLeast(q[i], 0.0, reader.PointerTo("Q") + "/" + std::to_string(i));
    RequireAtMost(q[i], 1e8, reader.PointerTo("Q") + "/" + std::to_string(i));
  }
  for (std::size_t i = 0; i < r.size(); ++i) {
    RequireAbove(r[i], 0.0, reader.PointerTo("R") + "/" + std::to_string(i));
    RequireAtMost(r[i], 1e8, reader.PointerTo("R") + "/" + std::to_string(i));
  }
  w.Q = Eigen::Map<const Eigen::VectorXd>(q.data(), q.size()).asDiagonal();
  w.R = Eigen::Map<const Eigen::VectorXd>(r.data(), r.size()).asDiagonal();
  return w;
}

TerrainDistribution ParseDistribution(const nlohmann::json& value, const std::string& pointer,
                                      double scale, const TerrainSpec& spec) {
  JsonObjectReader reader(value, pointer);
  const std::string type = reader.String("type");
  const auto in_range = [&](double si, const std::string& field) {
    if (si < spec.lower || si > spec.upper) {
      throw InputError(field, "must lie in the model's " + spec.parameter + " range [" +
                                  FormatNumber(spec.lower / scale) + ", " +
                                  FormatNumber(spec.upper / scale) + "]");
    }
  };
  TerrainDistribution out;
  if (type == "uniform" || type == "normal") {
    const double low = reader.Number("low") * scale;
    const double high = reader.Number("high") * scale;
    if (!(low < high)) {
      throw InputError(reader.PointerTo("low"), "must be < high (got " + FormatNumber(low / scale) +
                                                    " >= " + FormatNumber(high / scale) + ")");
    }
    in_range(low, reader.PointerTo("low"));
    in_range(high, reader.PointerTo("high"));
    if (type == "uniform") {
      out = TerrainDistribution::Uniform(low, high);
    } else {
      const double mean = reader.Number("mean") * scale;
      const double stddev = reader.Number("stddev") * scale;
      RequireAbove(stddev, 0.0, reader.PointerTo("stddev"));
      // Rejection sampling needs the truncation range to hold real probability mass.
      if (mean < low - 4 * stddev || mean > high + 4 * stddev) {
        throw InputError(reader.PointerTo("mean"),
                         "must lie within 4 stddev of [low, high] (the truncated range would hold "
                         "almost no probability)");
      }
      out = TerrainDistribution::Normal(mean, stddev, low, high);
    }
  } else if (type == "discrete") {
    std::vector<double> values = reader.NumberArray("values");
    const std::string values_pointer = reader.PointerTo("values");
    if (values.size() > 64) throw InputError(values_pointer, "must have at most 64 entries");
    for (std::size_t i = 0; i < values.size(); ++i) {
      values[i] *= scale;
      in_range(values[i], values_pointer + "/" + std::to_string(i));
    }
    std::vector<double> probabilities(values.size(), 1.0 / values.size());
    if (reader.Has("probabilities")) {
      probabilities = reader.NumberArray("probabilities", static_cast<int>(values.size()));
      double total = 0.0;
      for (std::size_t i = 0; i < probabilities.size(); ++i) {
        RequireAtLeast(probabilities[i], 0.0, reader.PointerTo("probabilities") + "/" + std::to_string(i));
        total += probabilities[i];
      }
      if (std::fabs(total - 1.0) > 1e-6) {
        throw InputError(reader.PointerTo("probabilities"),
                         "must sum to 1 (got " + FormatNumber(total) + ")");
      }
    }
    out = TerrainDistribution::Discrete(values, probabilities);
  } else {
    throw InputError(reader.PointerTo("type"),
                     "must be one of uniform, discrete, normal (got \"" + type + "\")");
  }
  reader.Finish();
  return out;
}

}  // namespace

std::string TrackingIndexName(TrackingIndex index) {
  return index == TrackingIndex::kTime ? "time" : "phase";
}

TrackingIndex ParseTrackingIndex(const std::string& name, const std::string& pointer) {
  if (name == "time") return TrackingIndex::kTime;
  if (name == "phase") return TrackingIndex::kPhase;
  throw InputError(pointer, "must be \"time\" or \"phase\" (got \"" + name + "\")");
}

double Problem::TerrainToSi(double value) const { return value * UnitScale(terrain_unit); }
double Problem::TerrainFromSi(double value) const { return value / UnitScale(terrain_unit); }

Problem ParseProblem(const nlohmann::json& document) {
  Problem problem;
  problem.source = document;
  JsonObjectReader root(document, "");
  problem.model = MakeModel(root.RequiredChild("model"), "/model");
  const HybridModel& model = *problem.model;
  const TerrainSpec spec = model.Terrain();

  {
    JsonObjectReader terrain(root.RequiredChild("terrain"), "/terrain");
    const std::string parameter = terrain.String("parameter", spec.parameter);
    if (parameter != spec.parameter) {
      throw InputError(terrain.PointerTo("parameter"), "must be \"" + spec.parameter + "\" for " +
                                                           model.name() + " (got \"" + parameter + "\")");
    }
    problem.terrain_unit = terrain.String("unit", spec.si_unit);
    if (std::find(spec.units.begin(), spec.units.end(), problem.terrain_unit) == spec.units.end()) {
      std::string known;
      for (const auto& u : spec.units) known += (known.empty() ? "" : ", ") + u;
      throw InputError(terrain.PointerTo("unit"), "must be one of " + known + " (got \"" + problem.terrain_unit + "\")");
    }
    const double scale = UnitScale(problem.terrain_unit);
    problem.terrain = ParseDistribution(terrain.RequiredChild("distribution"),
                                        terrain.PointerTo("distribution"), scale, spec);
    problem.terrain_nominal = terrain.Number("nominal") * scale;
    if (problem.terrain_nominal < problem.terrain.low() - 1e-12 ||
        problem.terrain_nominal > problem.terrain.high() + 1e-12) {
      throw InputError(terrain.PointerTo("nominal"),
                       "must lie in the distribution's range [" +
                           FormatNumber(problem.terrain.low() / scale) + ", " +
                           FormatNumber(problem.terrain.high() / scale) + "] (got " +
                           FormatNumber(problem.terrain_nominal / scale) + ")");
    }
    terrain.Finish();
  }
  {
    JsonObjectReader lqr(root.RequiredChild("lqr"), "/lqr");
    problem.lqr = ParseWeights(lqr, model);
    lqr.Finish();
  }
  problem.tracking = problem.lqr;
  if (const nlohmann::json* tracking_json = root.Child("tracking")) {
    JsonObjectReader tracking(*tracking_json, "/tracking");
    problem.tracking_index = ParseTrackingIndex(tracking.String("index", "time"), tracking.PointerTo("index"));
    if (tracking.Has("Q") || tracking.Has("R")) problem.tracking = ParseWeights(tracking, model);
    tracking.Finish();
  }
  root.Finish();
  return problem;
}

}  // namespace rlc
