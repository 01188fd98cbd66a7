#include "fuzz_targets.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "common/json_reader.h"
#include "server/api.h"
#include "server/phase_data.h"
#include "server/store/sqlite_job_store.h"
#include "solver/problem.h"
#include "solver/result.h"
#include "solver/robust_cycle.h"

namespace rlc::fuzz {
namespace {

const std::string kSourceDir = RLC_SOURCE_DIR;

// The result of a real small solve (12 knots, 3 samples), stored for the API's routes.
const nlohmann::json& StoredResult() {
  static const nlohmann::json result = [] {
    std::ifstream in(kSourceDir + "/tests/fuzz/corpus/result/small_result.json");
    std::stringstream text;
    text << in.rdbuf();
    return nlohmann::json::parse(text.str());
  }();
  return result;
}

void ReplaceAll(std::string* text, const std::string& from, const std::string& to) {
  for (std::size_t at = text->find(from); at != std::string::npos; at = text->find(from, at + to.size())) {
    text->replace(at, from.size(), to);
  }
}

HttpRequest ParseRequest(const std::string& input) {
  HttpRequest r;
  std::size_t line_end = input.find('\n');
  const std::string first = input.substr(0, line_end);
  const std::size_t space = first.find(' ');
  r.method = first.substr(0, space);
  const std::string target = space == std::string::npos ? "/" : first.substr(space + 1);
  const std::size_t question = target.find('?');
  r.path = target.substr(0, question);
  if (question != std::string::npos) {
    std::stringstream query(target.substr(question + 1));
    for (std::string pair; std::getline(query, pair, '&');) {
      const std::size_t eq = pair.find('=');
      r.query[pair.substr(0, eq)] = eq == std::string::npos ? "" : pair.substr(eq + 1);
    }
  }
  std::size_t at = line_end == std::string::npos ? input.size() : line_end + 1;
  while (at < input.size()) {
    line_end = input.find('\n', at);
    const std::string line = input.substr(at, line_end == std::string::npos ? std::string::npos : line_end - at);
    at = line_end == std::string::npos ? input.size() : line_end + 1;
    if (line.empty()) break;
    const std::size_t colon = line.find(':');
    std::string name = line.substr(0, colon);
    for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::string value = colon == std::string::npos ? "" : line.substr(colon + 1);
    if (!value.empty() && value[0] == ' ') value.erase(0, 1);
    r.headers[name] = value;
  }
  r.body = input.substr(at);
  return r;
}

}  // namespace

std::string CheckProblemText(const std::string& text) {
  try {
    const Problem problem = ParseProblem(ParseJsonText(text));
    // What an accepted problem promises the solver: samples inside the model's terrain range,
    // probabilities that are finite and sum to 1.
    const std::vector<CycleSample> samples = MakeSamples(problem);
    const TerrainSpec spec = problem.model->Terrain();
    double total = 0.0;
    for (const CycleSample& s : samples) {
      if (!(s.value >= spec.lower && s.value <= spec.upper)) return "a sample outside the model's terrain range";
      if (!std::isfinite(s.probability) || s.probability < 0.0) return "a sample probability that is not >= 0";
      total += s.probability;
    }
    if (samples.empty() || std::fabs(total - 1.0) > 1e-6) return "sample probabilities that do not sum to 1";
  } catch (const InputError&) {
    // The expected answer to bad input.
  }
  return "";
}

std::string CheckResultText(const std::string& text) {
  nlohmann::json document;
  try {
    document = ParseJsonText(text);
  } catch (const InputError&) {
    return "";
  }
  try {
    const LoadedResult loaded = LoadResult(document);
    PhaseData(document, 2);
    CycleLayout layout;
    Multipliers multipliers;
    ResultInitialGuess(loaded.problem, document, &layout, &multipliers);
  } catch (const InputError&) {
  }
  return "";
}

std::string CheckApiRequest(const std::string& raw) {
  SqliteJobStore store(":memory:");
  SubmitRequest solve;
  solve.model = "compass_gait";
  solve.request = StoredResult().at("problem");
  solve.request_hash = CanonicalHash(solve.request);
  const std::string done = store.Submit(solve, 0).job.id;
  store.Claim("fuzz", 60);
  store.Complete(done, "fuzz", StoredResult(), 1.0, "solve_succeeded", nullptr);
  const std::string queued = store.Submit(solve, 0).job.id;
  SubmitRequest simulation;
  simulation.kind = JobKind::kSimulation;
  simulation.model = "compass_gait";
  simulation.parent_id = done;
  simulation.request = {{"solve_id", done}};
  simulation.request_hash = CanonicalHash(simulation.request);
  const std::string simulated = store.Submit(simulation, 0).job.id;

  ApiLimits limits;
  limits.max_queued = 5;
  const Api api(store, limits, kSourceDir + "/static");

  std::string input = raw;
  ReplaceAll(&input, "{solve}", done);
  ReplaceAll(&input, "{queued}", queued);
  ReplaceAll(&input, "{simulation}", simulated);
  const HttpRequest request = ParseRequest(input);
  const HttpResponse response = api.Handle(request);

  if (response.status < 200 || response.status > 599) return "status " + std::to_string(response.status);
  // Bad input is never an internal error; 503 is the store's (and cannot happen in memory).
  if (response.status >= 500) return "status " + std::to_string(response.status) + ": " + response.body.substr(0, 300);
  if (response.content_type == "application/json" || response.content_type == "application/problem+json") {
    if (nlohmann::json::parse(response.body, nullptr, false).is_discarded()) return "a JSON response that is not JSON";
    // Problems echo parts of the request (its path, a query value): only a path the request did
    // not carry anywhere counts.
    if (response.content_type == "application/problem+json" && response.body.find(kSourceDir) != std::string::npos &&
        input.find(kSourceDir) == std::string::npos) {
      return "a problem that names the server's files: " + response.body.substr(0, 300);
    }
  }
  return "";
}

}  // namespace rlc::fuzz
