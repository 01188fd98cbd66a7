#include "solver/export.h"

#include <cstdint>
#include <deque>
#include <cstdio>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "common/npz.h"
#include "solver/result.h"

namespace rlc {
namespace {

// A column of a table: numbers, integers, booleans or strings (a null number is NaN).
struct Column {
  enum class Type { kNumber, kInteger, kBool, kString };
  std::string name;
  Type type = Type::kNumber;
  std::vector<double> numbers;
  std::vector<std::int64_t> integers;
  std::vector<bool> bools;
  std::vector<std::string> strings;
};

struct Table {
  std::string name;
  std::deque<Column> columns;  // a deque: references to its columns stay valid as columns are added

  Column& Add(const std::string& column, Column::Type type) {
    columns.push_back({column, type, {}, {}, {}, {}});
    return columns.back();
  }
  std::size_t rows() const {
    if (columns.empty()) return 0;
    const Column& c = columns.front();
    return c.numbers.size() + c.integers.size() + c.bools.size() + c.strings.size();
  }
};

const nlohmann::json& Member(const nlohmann::json& object, const std::string& key, const std::string& pointer) {
  if (!object.is_object()) throw InputError(pointer, "must be an object (got " + JsonTypeName(object) + ")");
  const auto it = object.find(key);
  if (it == object.end()) throw InputError(pointer + "/" + EscapePointerToken(key), "is required");
  return *it;
}

const nlohmann::json& Array(const nlohmann::json& value, const std::string& pointer) {
  if (!value.is_array()) throw InputError(pointer, "must be an array (got " + JsonTypeName(value) + ")");
  return value;
}

std::string Text(const nlohmann::json& value) { return value.is_string() ? value.get<std::string>() : ""; }

bool IsSimulation(const nlohmann::json& document) {
  return document.is_object() && document.contains("walkers") && document.contains("walker_count");
}

std::vector<Table> ResultTables(const nlohmann::json& result) {
  const LoadedResult loaded = LoadResult(result);  // every field checked, with its pointer
  const std::vector<std::string> states = loaded.problem.model->StateNames();
  const std::vector<std::string> inputs = loaded.problem.model->InputNames();
  const Tape& tape = loaded.tape;
  const int nx = static_cast<int>(states.size());

  Table t{"tape", {}};
  Column& time = t.Add("t", Column::Type::kNumber);
  time.numbers = tape.t;
  for (int i = 0; i < nx; ++i) {
    Column& c = t.Add(states[i], Column::Type::kNumber);
    for (const Eigen::VectorXd& x : tape.x) c.numbers.push_back(x[i]);
  }
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    Column& c = t.Add(inputs[i], Column::Type::kNumber);
    for (const Eigen::VectorXd& u : tape.u) c.numbers.push_back(u[static_cast<int>(i)]);
  }
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < nx; ++j) {
      Column& c = t.Add("S_" + std::to_string(i) + "_" + std::to_string(j), Column::Type::kNumber);
      for (const Eigen::MatrixXd& S : tape.S) c.numbers.push_back(S(i, j));
    }
  }

  Table s{"samples", {}};
  const nlohmann::json& samples = result.at("samples");
  Column& value = s.Add("value", Column::Type::kNumber);
  Column& probability = s.Add("probability", Column::Type::kNumber);
  Column& nominal = s.Add("nominal", Column::Type::kBool);
  Column& pre_knot = s.Add("pre_impact_knot", Column::Type::kInteger);
  Column& projected = s.Add("projected_knot", Column::Type::kInteger);
  Column& cost = s.Add("cost", Column::Type::kNumber);
  std::vector<Column*> pre, post;
  for (const std::string& name : states) pre.push_back(&s.Add("pre_impact_" + name, Column::Type::kNumber));
  for (const std::string& name : states) post.push_back(&s.Add("post_impact_" + name, Column::Type::kNumber));
  for (std::size_t n = 0; n < samples.size(); ++n) {
    const std::string at = "/samples/" + std::to_string(n);
    const nlohmann::json& sample = samples[n];
    value.numbers.push_back(sample.at("value").get<double>());
    probability.numbers.push_back(sample.at("probability").get<double>());
    nominal.bools.push_back(sample.at("nominal").get<bool>());
    pre_knot.integers.push_back(sample.at("pre_impact_knot").get<std::int64_t>());
    projected.integers.push_back(sample.at("projected_knot").get<std::int64_t>());
    cost.numbers.push_back(RequireFiniteNumber(Member(sample, "cost", at), at + "/cost"));
    const std::vector<double> xm = sample.at("pre_impact_state").get<std::vector<double>>();
    const std::vector<double> xp = sample.at("post_impact_state").get<std::vector<double>>();
    for (int i = 0; i < nx; ++i) {
      pre[i]->numbers.push_back(xm[i]);
      post[i]->numbers.push_back(xp[i]);
    }
  }
  return {t, s};
}

std::vector<Table> SimulationTables(const nlohmann::json& simulation) {
  const nlohmann::json& walkers = Array(Member(simulation, "walkers", ""), "/walkers");
  Table w{"walkers", {}};
  Column& walker = w.Add("walker", Column::Type::kInteger);
  Column& steps = w.Add("steps", Column::Type::kInteger);
  Column& survived = w.Add("survived", Column::Type::kBool);
  Column& reason = w.Add("fall_reason", Column::Type::kString);
  Column& max_input = w.Add("max_abs_input", Column::Type::kNumber);
  Table r{"trajectories", {}};
  Column& r_walker = r.Add("walker", Column::Type::kInteger);
  Column& r_step = r.Add("step", Column::Type::kInteger);
  Column& r_terrain = r.Add("terrain", Column::Type::kNumber);
  Column& r_t = r.Add("t", Column::Type::kNumber);
  std::vector<Column*> r_x;  // made at the first recorded state, whose size they all share
  int nx = -1;
  for (std::size_t k = 0; k < walkers.size(); ++k) {
    const std::string at = "/walkers/" + std::to_string(k);
    const nlohmann::json& one = walkers[k];
    walker.integers.push_back(static_cast<std::int64_t>(k));
    steps.integers.push_back(RequireInteger(Member(one, "steps", at), at + "/steps"));
    const nlohmann::json& alive = Member(one, "survived", at);
    if (!alive.is_boolean()) throw InputError(at + "/survived", "must be true or false");
    survived.bools.push_back(alive.get<bool>());
    reason.strings.push_back(Text(one.value("fall_reason", nlohmann::json())));
    max_input.numbers.push_back(RequireFiniteNumber(Member(one, "max_abs_input", at), at + "/max_abs_input"));
    const nlohmann::json trajectory = one.value("trajectory", nlohmann::json::array());
    Array(trajectory, at + "/trajectory");
    for (std::size_t step = 0; step < trajectory.size(); ++step) {
      const std::string st = at + "/trajectory/" + std::to_string(step);
      const std::vector<double> times = RequireNumberArray(Member(trajectory[step], "t", st), st + "/t");
      const nlohmann::json& xs = Array(Member(trajectory[step], "x", st), st + "/x");
      const double terrain = RequireFiniteNumber(Member(trajectory[step], "terrain", st), st + "/terrain");
      if (xs.size() != times.size()) throw InputError(st + "/x", "must have one state per time");
      for (std::size_t i = 0; i < times.size(); ++i) {
        const std::vector<double> x = RequireNumberArray(xs[i], st + "/x/" + std::to_string(i), nx);
        if (nx < 0) {
          nx = static_cast<int>(x.size());
          for (int j = 0; j < nx; ++j) r_x.push_back(&r.Add("x_" + std::to_string(j), Column::Type::kNumber));
        }
        r_walker.integers.push_back(static_cast<std::int64_t>(k));
        r_step.integers.push_back(static_cast<std::int64_t>(step));
        r_terrain.numbers.push_back(terrain);
        r_t.numbers.push_back(times[i]);
        for (int j = 0; j < nx; ++j) r_x[j]->numbers.push_back(x[j]);
      }
    }
  }
  return {w, r};
}

std::vector<Table> Tables(const nlohmann::json& document) {
  if (LooksLikeResult(document)) return ResultTables(document);
  if (IsSimulation(document)) return SimulationTables(document);
  throw InputError("", "is neither a solve result (\"tape\", \"problem\") nor a simulation (\"walkers\")");
}

std::string CsvField(const Column& c, std::size_t row) {
  switch (c.type) {
    case Column::Type::kNumber: {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g", c.numbers[row]);
      return buffer;
    }
    case Column::Type::kInteger: return std::to_string(c.integers[row]);
    case Column::Type::kBool: return c.bools[row] ? "true" : "false";
    case Column::Type::kString: break;
  }
  const std::string& text = c.strings[row];
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char ch : text) quoted += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return quoted + "\"";
}

}  // namespace

std::vector<std::string> ExportTables(const nlohmann::json& document) {
  std::vector<std::string> names;
  for (const Table& t : Tables(document)) names.push_back(t.name);
  return names;
}

std::string ExportCsv(const nlohmann::json& document, const std::string& table) {
  const std::vector<Table> tables = Tables(document);
  const Table* chosen = table.empty() ? &tables.front() : nullptr;
  std::string known;
  for (const Table& t : tables) {
    if (t.name == table) chosen = &t;
    known += (known.empty() ? "" : ", ") + t.name;
  }
  if (!chosen) throw InputError("table", "must be one of " + known + " (got \"" + table + "\")");
  std::string out;
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "," + std::string.
  for (std::size_t j = 0; j < chosen->columns.size(); ++j) {
    if (j) out += ',';
    out += chosen->columns[j].name;
  }
  out += "\r\n";
  for (std::size_t i = 0; i < chosen->rows(); ++i) {
    for (std::size_t j = 0; j < chosen->columns.size(); ++j) {
      if (j) out += ',';
      out += CsvField(chosen->columns[j], i);
    }
    out += "\r\n";
  }
  return out;
}

std::string ExportNpz(const nlohmann::json& document) {
  NpzWriter npz;
  if (LooksLikeResult(document)) {
    // The tape also as arrays: t (n), x (n, nx), u (n, nu), S (n, nx, nx), and the names.
    const LoadedResult loaded = LoadResult(document);
    const Tape& tape = loaded.tape;
    const std::size_t n = tape.t.size(), nx = tape.x.front().size(), nu = tape.u.front().size();
    std::vector<double> x, u, S;
    for (std::size_t k = 0; k < n; ++k) {
      x.insert(x.end(), tape.x[k].data(), tape.x[k].data() + nx);
      u.insert(u.end(), tape.u[k].data(), tape.u[k].data() + nu);
      for (std::size_t i = 0; i < nx; ++i) {
        for (std::size_t j = 0; j < nx; ++j) S.push_back(tape.S[k](static_cast<int>(i), static_cast<int>(j)));
      }
    }
    npz.AddDoubles("t", {n}, tape.t);
    npz.AddDoubles("x", {n, nx}, x);
    npz.AddDoubles("u", {n, nu}, u);
    npz.AddDoubles("S", {n, nx, nx}, S);
    npz.AddStrings("state_names", loaded.problem.model->StateNames());
    npz.AddStrings("input_names", loaded.problem.model->InputNames());
    npz.AddIntegers("post_impact_knot", {}, {tape.post_impact_knot});
    npz.AddIntegers("pre_impact_knot", {}, {tape.pre_impact_knot});
  }
  for (const Table& t : Tables(document)) {
    for (const Column& c : t.columns) {
      const std::string name = t.name + "/" + c.name;
      switch (c.type) {
        case Column::Type::kNumber: npz.AddDoubles(name, {c.numbers.size()}, c.numbers); break;
        case Column::Type::kInteger: npz.AddIntegers(name, {c.integers.size()}, c.integers); break;
        case Column::Type::kBool: npz.AddBools(name, {c.bools.size()}, c.bools); break;
        case Column::Type::kString: npz.AddStrings(name, c.strings); break;
      }
    }
  }
  return npz.Bytes();
}

}  // namespace rlc
