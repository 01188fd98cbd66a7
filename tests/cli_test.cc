// The `rlc` command line, in process (rlc::RunCli with string streams) and once as the real
// binary: JSON on stdout, exit code 2 with a one-line message for bad input, 1 for a failed
// computation.

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/json_reader.h"
#include "server/cli.h"
#include "solver/gait_reference.h"
#include "solver/problem.h"
#include "solver/simulator.h"
#include "test_support.h"

namespace rlc {
namespace {

using nlohmann::json;
using test_support::SourcePath;

struct CliResult {
  int code;
  std::string out;
  std::string err;
};

CliResult RunInProcess(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  const int code = RunCli(args, out, err);
  return {code, out.str(), err.str()};
}

// Temporary files carry the process id, so that concurrent runs (ctest -j, a release and a
// sanitizer build at once) never share one.
std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/rlc_cli_test_" + std::to_string(::getpid()) + "_" + name;
}

// A file that exists for the lifetime of the object.
class TempFile {
 public:
  TempFile(const std::string& name, const std::string& text) : path_(TempPath(name)) {
    std::ofstream(path_) << text;
  }
  ~TempFile() { std::remove(path_.c_str()); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

// Exit code 2, nothing on stdout, and on stderr one line "rlc: ..." that contains `mentions`;
// a usage error may follow that line with the usage text, nothing else.
void ExpectBadInput(const CliResult& r, const std::string& mentions) {
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  const std::string first = FirstLine(r.err);
  EXPECT_EQ(first.rfind("rlc: ", 0), 0u) << r.err;
  EXPECT_NE(first.find(mentions), std::string::npos) << "'" << first << "' should mention " << mentions;
  ASSERT_GT(r.err.size(), first.size());
  const std::string rest = r.err.substr(first.size() + 1);
  EXPECT_TRUE(rest.empty() || rest.rfind("usage:\n", 0) == 0) << "after the message: " << rest;
}

TEST(CliTest, PassivePrintsTheGaitAsJson) {
  const CliResult r = RunInProcess({"passive", SourcePath("examples/compass_gait_passive.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  ASSERT_EQ(out.at("post_impact_state").size(), 4u);
  for (const json& v : out.at("post_impact_state")) EXPECT_TRUE(v.is_number());
  const double period = out.at("period");
  EXPECT_GT(period, 0.72);
  EXPECT_LT(period, 0.75);
  EXPECT_EQ(out.at("slope"), 0.0525);
  EXPECT_EQ(out.at("terrain_unit"), "rad");
  EXPECT_TRUE(out.at("stable").get<bool>());
  ASSERT_EQ(out.at("return_map_eigenvalues").size(), 4u);
  for (const json& e : out.at("return_map_eigenvalues")) {
    const double re = e.at("re"), im = e.at("im"), abs = e.at("abs");
    EXPECT_NEAR(abs, std::hypot(re, im), 1e-12);
    EXPECT_LT(abs, 1.0);
  }
  EXPECT_EQ(out.at("state_names").size(), 4u);
  EXPECT_LT(out.at("residual").get<double>(), 1e-9);
}

TEST(CliTest, PassiveOnFiveDegreesReportsTheUnitAndInstability) {
  const CliResult r = RunInProcess({"passive", SourcePath("examples/compass_gait_rough.json")});
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_EQ(out.at("terrain_unit"), "deg");
  EXPECT_NEAR(out.at("terrain").get<double>(), 5.0, 1e-12);
  EXPECT_NEAR(out.at("slope").get<double>(), 5.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_FALSE(out.at("stable").get<bool>());
  EXPECT_GT(out.at("return_map_eigenvalues")[0].at("abs").get<double>(), 1.0);
}

TEST(CliTest, SimulatePrintsTheWalkersAsJson) {
  const CliResult r = RunInProcess({"simulate", SourcePath("examples/compass_gait_rough.json"), "--walkers",
                           "2", "--steps", "5", "--seed", "3"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  ASSERT_EQ(out.at("walkers").size(), 2u);
  EXPECT_EQ(out.at("walker_count"), 2);
  EXPECT_EQ(out.at("steps"), 5);
  EXPECT_EQ(out.at("seed"), 3);
  EXPECT_EQ(out.at("reference"), "passive");
  const double mean = out.at("mean_steps");
  // The same walk by the library (the passive reference, seed 3): the CLI prints its walkers.
  {
    const Problem problem = ParseProblem(ParseJsonText(test_support::ReadSourceFile("examples/compass_gait_rough.json")));
    const PassiveReference reference = MakePassiveReference(problem);
    SimulationOptions options;
    options.walkers = 2;
    options.steps = 5;
    options.seed = 3;
    options.index = problem.tracking_index;
    const SimulationReport report =
        SimulateWalkers(*problem.model, reference.tape, problem.tracking.R, problem.terrain, options);
    EXPECT_EQ(out.at("survivors"), report.survivors);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(out.at("walkers")[i].at("steps"), report.walkers[i].steps) << i;
      EXPECT_EQ(out.at("walkers")[i].at("survived"), report.walkers[i].survived) << i;
    }
  }
  double sum = 0;
  for (const json& w : out.at("walkers")) sum += w.at("steps").get<double>();
  EXPECT_DOUBLE_EQ(mean, sum / 2);
  // Progress goes to stderr, never into the JSON.
  EXPECT_NE(r.err.find("rlc simulate:"), std::string::npos) << r.err;
  // The same command gives the same answer.
  const CliResult again = RunInProcess({"simulate", SourcePath("examples/compass_gait_rough.json"),
                               "--walkers", "2", "--steps", "5", "--seed", "3", "--threads", "1"});
  EXPECT_EQ(json::parse(again.out), out);
}

// (python/tests/test_export.py reads these files with numpy and checks a result's tables too.)
TEST(CliTest, ExportWritesASimulationAsCsvAndNpz) {
  const CliResult walked = RunInProcess({"simulate", SourcePath("examples/compass_gait_rough.json"), "--walkers", "2",
                                         "--steps", "3", "--seed", "3", "--record-walkers", "1", "--record-steps", "1"});
  ASSERT_EQ(walked.code, 0) << walked.err;
  const std::string file = TempPath("walk.json");
  std::ofstream(file) << walked.out;
  const json walk = json::parse(walked.out);

  const CliResult walkers = RunInProcess({"export", file, "--format", "csv"});
  ASSERT_EQ(walkers.code, 0) << walkers.err;
  EXPECT_EQ(walkers.out.substr(0, walkers.out.find("\r\n")), "walker,steps,survived,fall_reason,max_abs_input");
  EXPECT_EQ(std::count(walkers.out.begin(), walkers.out.end(), '\n'), 3);  // the header and two walkers
  const CliResult trajectories = RunInProcess({"export", file, "--format", "csv", "--table", "trajectories"});
  ASSERT_EQ(trajectories.code, 0) << trajectories.err;
  const std::size_t states = walk.at("walkers")[0].at("trajectory")[0].at("x").size();
  EXPECT_EQ(std::count(trajectories.out.begin(), trajectories.out.end(), '\n'), static_cast<long>(1 + states));

  const CliResult npz = RunInProcess({"export", file, "--format", "npz"});
  ASSERT_EQ(npz.code, 0) << npz.err;
  EXPECT_EQ(npz.out.substr(0, 4), std::string("PK\x03\x04"));
  EXPECT_EQ(npz.out.substr(npz.out.size() - 22, 4), std::string("PK\x05\x06"));  // end of central directory
  EXPECT_NE(npz.out.find("trajectories/x_0.npy"), std::string::npos);
  EXPECT_NE(npz.out.find("\x93NUMPY\x01"), std::string::npos);

  EXPECT_EQ(RunInProcess({"export", file, "--format", "xml"}).code, 2);
  EXPECT_EQ(RunInProcess({"export", file, "--format", "csv", "--table", "tape"}).code, 2);  // a simulation has none
  EXPECT_EQ(RunInProcess({"export", SourcePath("examples/compass_gait_rough.json"), "--format", "csv"}).code, 2);
  std::remove(file.c_str());
}

TEST(CliTest, AnalyzePrintsTheCycleMeasures) {
  const CliResult r = RunInProcess({"analyze", SourcePath("examples/compass_gait_rough.json"), "--walkers", "3",
                                    "--steps", "20", "--constant-steps", "20", "--seed", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_EQ(out.at("reference"), "passive");
  EXPECT_EQ(out.at("return_map").at("closed_loop").at("eigenvalues").size(), 4u);
  EXPECT_GT(out.at("return_map").at("open_loop").at("spectral_radius").get<double>(), 1.0);
  EXPECT_EQ(out.at("monte_carlo").at("walkers"), 3);
  EXPECT_TRUE(out.at("mean_first_passage").contains("lower_95"));
  EXPECT_EQ(out.at("constant_terrain").at("values").size(), out.at("constant_terrain").at("steps").size());
  ExpectBadInput(RunInProcess({"analyze", SourcePath("examples/compass_gait_rough.json"), "--index", "sideways"}),
                 "--index");
}

TEST(CliTest, DeadbeatPrintsTheLawAndRefusesOtherModels) {
  const CliResult r = RunInProcess({"deadbeat", SourcePath("examples/slip_robust.json"), "--points", "5"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json out = json::parse(r.out);
  EXPECT_DOUBLE_EQ(out.at("apex_height").get<double>(), 1.0);
  ASSERT_EQ(out.at("points").size(), 5u);
  EXPECT_NEAR(out.at("points")[0].at("height").get<double>(), 0.05, 1e-12);   // earliest: highest ground
  EXPECT_NEAR(out.at("points")[4].at("height").get<double>(), -0.05, 1e-12);
  ExpectBadInput(RunInProcess({"deadbeat", SourcePath("examples/compass_gait_rough.json")}), "/model/name");
}

TEST(CliTest, BadFlagsAreUsageErrors) {
  const std::string file = SourcePath("examples/compass_gait_rough.json");
  ExpectBadInput(RunInProcess({"simulate", file, "--walkers", "0"}), "--walkers");
  ExpectBadInput(RunInProcess({"simulate", file, "--walkers", "-3"}), "--walkers");
  ExpectBadInput(RunInProcess({"simulate", file, "--steps", "abc"}), "--steps");
  ExpectBadInput(RunInProcess({"simulate", file, "--steps", "5x"}), "--steps");
  ExpectBadInput(RunInProcess({"simulate", file, "--steps", "99999999999999999999"}), "--steps");
  ExpectBadInput(RunInProcess({"simulate", file, "--speed", "3"}), "--speed");
  ExpectBadInput(RunInProcess({"simulate", file, "--seed"}), "--seed");
  ExpectBadInput(RunInProcess({"simulate", file, "--seed", "1", "--seed", "2"}), "--seed");
  ExpectBadInput(RunInProcess({"simulate", file, "--index", "space"}), "--index");
  ExpectBadInput(RunInProcess({"simulate", file, "extra"}), "extra");
  ExpectBadInput(RunInProcess({"simulate", "--walkers", "2"}), "FILE");
  ExpectBadInput(RunInProcess({"passive"}), "passive");
  ExpectBadInput(RunInProcess({"fly"}), "fly");
  // One store: --store (a file or a postgres:// URL) or the older --db, never both.
  ExpectBadInput(RunInProcess({"worker", "--store", "a.db", "--db", "b.db"}), "--store or --db");
  ExpectBadInput(RunInProcess({"serve", "--store", "postgres://h/d", "--db", "b.db"}), "--store or --db");
}

// `rlc sweep` plans exactly as the API does: a bad sweep exits 2 naming the field and stores
// nothing; a good one is queued on the store (here without workers, so it stays queued).
TEST(CliTest, SweepIsCheckedThenQueuedOnTheStore) {
  nlohmann::json sweep = nlohmann::json::parse(test_support::ReadSourceFile("examples/sweep_terrain_width.json"));
  sweep["grid"][0]["pointer"] = "/terrain/distribution/hihg";
  const TempFile bad("bad_sweep.json", sweep.dump());
  const std::string store = TempPath("sweep.db");
  ExpectBadInput(RunInProcess({"sweep", bad.path(), "--store", store}), "/grid/0/pointer");
  ExpectBadInput(RunInProcess({"sweep", "--store", store}), "SWEEP.json");
  EXPECT_FALSE(std::filesystem::exists(store)) << "a refused sweep opened the store";

  const TempFile good("good_sweep.json", test_support::ReadSourceFile("examples/sweep_terrain_width.json"));
  const CliResult r = RunInProcess({"sweep", good.path(), "--store", store});
  EXPECT_EQ(r.code, 0) << r.err;
  const json status = json::parse(r.out);
  EXPECT_EQ(status.value("state", ""), "running");
  EXPECT_EQ(status.value("point_count", 0), 6);
  EXPECT_EQ(status["counts"]["queued"], 6);
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((store + suffix).c_str());
}

TEST(CliTest, NoArgumentsPrintsUsageAndHelpSucceeds) {
  const CliResult none = RunInProcess({});
  EXPECT_EQ(none.code, 2);
  EXPECT_TRUE(none.out.empty());
  EXPECT_EQ(none.err.rfind("usage:", 0), 0u);
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--help"}, {"help"}, {"-h"}}) {
    const CliResult help = RunInProcess(args);
    EXPECT_EQ(help.code, 0) << args[0];
    EXPECT_EQ(help.out.rfind("usage:", 0), 0u) << help.out;
    // The overview names every command.
    for (const char* command : {"passive", "deadbeat", "solve", "simulate", "analyze", "sweep", "cancel", "serve", "worker"}) {
      EXPECT_NE(help.out.find(std::string("  ") + command + " "), std::string::npos) << command << " in " << help.out;
    }
  }
}

// `rlc CMD --help` and `rlc help CMD`: the command's arguments and every flag, exit 0.
TEST(CliTest, EveryCommandHasItsHelp) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> commands = {
      {"passive", {"PROBLEM.json"}},
      {"deadbeat", {"PROBLEM.json", "--points"}},
      {"solve", {"PROBLEM.json", "-o,--output", "--warm-start"}},
      {"simulate", {"FILE", "--walkers", "--steps", "--seed", "--index", "--threads", "--record-walkers", "--record-steps"}},
      {"analyze", {"FILE", "--constant-steps"}},
      {"sweep", {"SWEEP.json", "--store", "--db", "--wait", "--max-queued"}},
      {"cancel", {"ID", "--store"}},
      {"serve", {"--bind", "--port", "--store", "--workers", "--static", "--token", "--cpu-seconds", "--memory-mb",
                 "--max-queued", "--lease-seconds", "--max-db-mb"}},
      {"worker", {"--store", "--cpu-seconds", "--memory-mb", "--lease-seconds", "--exit-when-idle", "--max-db-mb"}}};
  for (const auto& [command, mentions] : commands) {
    for (const CliResult& r : {RunInProcess({command, "--help"}), RunInProcess({"help", command})}) {
      EXPECT_EQ(r.code, 0) << command << ": " << r.err;
      EXPECT_TRUE(r.err.empty()) << r.err;
      EXPECT_NE(r.out.find("rlc " + command), std::string::npos) << r.out;
      for (const std::string& m : mentions) EXPECT_NE(r.out.find(m), std::string::npos) << command << " help lacks " << m;
    }
  }
  ExpectBadInput(RunInProcess({"help", "fly"}), "unknown command fly");
}

// The commit a build records: git's 40 hex digits in a checkout; elsewhere (a tarball, the Docker
// context) what RLC_SOURCE_COMMIT said at build time, or "unknown".
void ExpectRecordedCommit(const std::string& commit) {
  if (std::filesystem::exists(SourcePath(".git"))) {
    EXPECT_EQ(commit.size(), 40u) << commit;
    EXPECT_EQ(commit.find_first_not_of("0123456789abcdef"), std::string::npos) << commit;
  } else {
    EXPECT_FALSE(commit.empty());
  }
}

// `rlc --version`: the version and the commit it was built from (cmake/rlc_version.cmake).
TEST(CliTest, VersionPrintsTheVersionAndSourceCommit) {
  for (const char* flag : {"--version", "version"}) {
    const CliResult r = RunInProcess({flag});
    EXPECT_EQ(r.code, 0);
    const std::string prefix = "rlc " RLC_VERSION " (source commit ";
    ASSERT_EQ(r.out.rfind(prefix, 0), 0u) << r.out;
    ExpectRecordedCommit(r.out.substr(prefix.size(), r.out.find_first_of(",)", prefix.size()) - prefix.size()));
  }
}

// --flag=value is --flag value; a switch needs no value (--wait, --exit-when-idle), and takes 0 or 1.
TEST(CliTest, FlagsTakeEqualsSignsAndSwitchesTakeNoValue) {
  const std::string file = SourcePath("examples/compass_gait_rough.json");
  const CliResult spaced = RunInProcess({"simulate", file, "--walkers", "2", "--steps", "5", "--seed", "3"});
  const CliResult equals = RunInProcess({"simulate", file, "--walkers=2", "--steps=5", "--seed=3"});
  ASSERT_EQ(spaced.code, 0) << spaced.err;
  ASSERT_EQ(equals.code, 0) << equals.err;
  EXPECT_EQ(json::parse(equals.out), json::parse(spaced.out));
  ExpectBadInput(RunInProcess({"simulate", file, "--walkers=0"}), "--walkers");
  ExpectBadInput(RunInProcess({"serve", "--port=99999"}), "--port");
  ExpectBadInput(RunInProcess({"serve", "--port=abc"}), "--port");
  ExpectBadInput(RunInProcess({"serve", "--prot=9090"}), "--prot");

  // A worker on an empty store with the switch alone, =1 and 1: it exits at once, 0.
  const std::string store = TempPath("switch.db");
  for (const std::vector<std::string>& args : {std::vector<std::string>{"--exit-when-idle"}, {"--exit-when-idle=1"},
                                               {"--exit-when-idle", "1"}}) {
    std::vector<std::string> command = {"worker", "--store", store};
    command.insert(command.end(), args.begin(), args.end());
    EXPECT_EQ(RunInProcess(command).code, 0) << args[0];
  }
  ExpectBadInput(RunInProcess({"worker", "--store", store, "--exit-when-idle=2"}), "--exit-when-idle");
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((store + suffix).c_str());
}

// A flag not given is read from its environment variable (README, "The service"); a bad value
// there names the variable, and a flag given overrides it.
TEST(CliTest, FlagsFallBackToTheirEnvironmentVariables) {
  const std::string store = TempPath("env.db");
  // The runner's own values, put back whatever happens.
  struct Restore {
    std::vector<std::pair<std::string, std::optional<std::string>>> saved;
    explicit Restore(std::initializer_list<const char*> names) {
      for (const char* name : names) {
        const char* value = std::getenv(name);
        saved.emplace_back(name, value ? std::optional<std::string>(value) : std::nullopt);
      }
    }
    ~Restore() {
      for (const auto& [name, value] : saved) value ? setenv(name.c_str(), value->c_str(), 1) : unsetenv(name.c_str());
    }
  } restore{"RLC_LEASE_SECONDS", "RLC_CPU_SECONDS"};
  unsetenv("RLC_CPU_SECONDS");
  setenv("RLC_LEASE_SECONDS", "0", 1);
  ExpectBadInput(RunInProcess({"worker", "--store", store, "--exit-when-idle"}),
                 "RLC_LEASE_SECONDS (for --lease-seconds) must be an integer in [1, 3600] (got 0)");
  EXPECT_EQ(RunInProcess({"worker", "--store", store, "--exit-when-idle", "--lease-seconds", "5"}).code, 0);
  setenv("RLC_LEASE_SECONDS", "5", 1);
  EXPECT_EQ(RunInProcess({"worker", "--store", store, "--exit-when-idle"}).code, 0);
  setenv("RLC_CPU_SECONDS", "abc", 1);
  ExpectBadInput(RunInProcess({"worker", "--store", store, "--exit-when-idle"}), "RLC_CPU_SECONDS (for --cpu-seconds)");
  ExpectBadInput(RunInProcess({"worker", "--store", store, "--exit-when-idle", "--cpu-seconds", "0"}),
                 "--cpu-seconds must be an integer");
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((store + suffix).c_str());
}

// `rlc cancel ID`: a queued sweep's every point ends cancelled; a second cancel, an unknown id and
// a missing store are bad input.
TEST(CliTest, CancelEndsASweepAndRefusesWhatHasEnded) {
  const TempFile good("cancel_sweep.json", test_support::ReadSourceFile("examples/sweep_terrain_width.json"));
  const std::string store = TempPath("cancel.db");
  const CliResult queued = RunInProcess({"sweep", good.path(), "--store=" + store});
  ASSERT_EQ(queued.code, 0) << queued.err;
  const std::string id = json::parse(queued.out).at("id");
  const CliResult r = RunInProcess({"cancel", id, "--store", store});
  ASSERT_EQ(r.code, 0) << r.err;
  const json status = json::parse(r.out);
  EXPECT_EQ(status.at("state"), "cancelled");
  EXPECT_EQ(status.at("counts").at("cancelled"), 6);
  // Refusals of what is there, not of the command line: no pointer to --help.
  const CliResult ended = RunInProcess({"cancel", id, "--store", store});
  ExpectBadInput(ended, "rlc: sweep " + id + " has ended (cancelled): nothing to cancel");
  EXPECT_EQ(ended.err.find("--help"), std::string::npos) << ended.err;
  ExpectBadInput(RunInProcess({"cancel", "ffffffffffffffff", "--store", store}), "rlc: no sweep or job");
  ExpectBadInput(RunInProcess({"cancel", id, "--store", TempPath("none.db")}), "no store at");
  ExpectBadInput(RunInProcess({"cancel", "--store", store}), "ID");
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((store + suffix).c_str());
}

// Every result records what computed it: the version and the source commit.
TEST(CliTest, ResultsRecordTheVersionAndCommit) {
  const CliResult r = RunInProcess({"simulate", SourcePath("examples/compass_gait_rough.json"), "--walkers", "1", "--steps", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json rlc = json::parse(r.out).at("rlc");
  EXPECT_EQ(rlc.at("version"), RLC_VERSION);
  ExpectRecordedCommit(rlc.at("commit"));
  // A solve too, also when it fails (an iteration limit of 3: exit 1, the result on stdout).
  json problem = json::parse(test_support::ReadSourceFile("examples/compass_gait_robust.json"));
  problem["transcription"]["knots"] = 12;
  problem["terrain"]["samples"]["count"] = 1;
  problem["solver"]["max_iterations"] = 3;
  const TempFile file("short_solve.json", problem.dump());
  const CliResult solve = RunInProcess({"solve", file.path()});
  EXPECT_EQ(solve.code, 1) << solve.err;
  EXPECT_EQ(json::parse(solve.out).at("rlc"), rlc);
}

// A failed solve whose samples crowd the mesh says which knots or ratio would give it room.
TEST(CliTest, AFailedSolveOnACrowdedMeshNamesTheMeshThatGivesRoom) {
  json problem = json::parse(test_support::ReadSourceFile("examples/compass_gait_robust.json"));
  problem["terrain"]["distribution"] = {{"type", "uniform"}, {"low", 4.0}, {"high", 6.0}};
  problem["terrain"]["samples"]["count"] = 9;
  problem["solver"]["max_iterations"] = 3;
  const TempFile file("crowded_solve.json", problem.dump());
  const CliResult solve = RunInProcess({"solve", file.path()});
  EXPECT_EQ(solve.code, 1) << solve.err;
  EXPECT_NE(solve.err.find("the solve failed: Ipopt status maximum_iterations_exceeded, likely because"), std::string::npos)
      << solve.err;
  EXPECT_NE(solve.err.find("/transcription/knots >= "), std::string::npos) << solve.err;
  EXPECT_NE(solve.err.find("/transcription/max_duration_ratio >= "), std::string::npos) << solve.err;
  // Each iteration's line shows how Ipopt got there: the barrier, the perturbation, the step sizes.
  const std::regex line(R"(iter +3 +objective \S+ +violation \S+ +dual \S+ +mu [1-9]\.\de[-+]\d+ +delta_w \S+ +)"
                        R"(alpha_pr ([1-9]\.\d\de-\d+|1\.00e\+00) +alpha_du \S+ +ls [1-9]\d* )");
  EXPECT_TRUE(std::regex_search(solve.err, line)) << solve.err;
}

TEST(CliTest, MissingAndMalformedFilesAreBadInput) {
  const std::string missing = TempPath("does_not_exist.json");
  ExpectBadInput(RunInProcess({"passive", missing}), "cannot open");
  ExpectBadInput(RunInProcess({"simulate", missing, "--steps", "3"}), "cannot open");

  const TempFile malformed("malformed.json", "{\"model\": {\"name\": \n");
  const CliResult r = RunInProcess({"passive", malformed.path()});
  ExpectBadInput(r, "not valid JSON");
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "exactly one line: " << r.err;

  const TempFile duplicate("duplicate.json", "{\"model\": 1, \"model\": 2}");
  ExpectBadInput(RunInProcess({"simulate", duplicate.path()}), "duplicate key");
}

TEST(CliTest, InvalidProblemNamesTheField) {
  std::string text = test_support::ReadSourceFile("examples/compass_gait_rough.json");
  text.replace(text.find("\"high\": 8.0"), std::string("\"high\": 8.0").size(), "\"high\": 1.0");
  const TempFile file("low_above_high.json", text);
  const CliResult r = RunInProcess({"simulate", file.path(), "--steps", "3"});
  ExpectBadInput(r, "/terrain/distribution/low");
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "exactly one line: " << r.err;
}

TEST(CliTest, AFailedComputationExitsWithOne) {
  // A valid problem with no passive gait (level ground, the walker falls): exit 1, not 2.
  const TempFile file(
      "level.json",
      R"({"model": {"name": "compass_gait"},
          "terrain": {"unit": "rad", "nominal": 0.0,
                      "distribution": {"type": "discrete", "values": [0.0]}},
          "lqr": {"Q": [10, 10, 1, 1], "R": [1]}})");
  const CliResult r = RunInProcess({"passive", file.path()});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_EQ(r.err.rfind("rlc: ", 0), 0u);
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "exactly one line: " << r.err;
}

// ----- the real binary -----

std::string ReadWhole(const std::string& path) {
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

int RunBinary(const std::string& arguments, std::string* out, std::string* err) {
  const std::string out_path = TempPath("binary.out");
  const std::string err_path = TempPath("binary.err");
  // Appended piecewise: GCC 12 warns (-Wrestrict, a false positive) on "'" + std::string(...).
  std::string command = "'";
  command.append(RLC_BINARY).append("' ").append(arguments);
  command.append(" > '").append(out_path).append("' 2> '").append(err_path).append("'");
  const int status = std::system(command.c_str());
  *out = ReadWhole(out_path);
  *err = ReadWhole(err_path);
  std::remove(out_path.c_str());
  std::remove(err_path.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CliBinaryTest, PassiveAndABadFlag) {
  std::string out, err;
  ASSERT_EQ(RunBinary("passive '" + SourcePath("examples/compass_gait_passive.json") + "'", &out, &err), 0)
      << err;
  const json gait = json::parse(out);
  EXPECT_EQ(gait.at("post_impact_state").size(), 4u);
  EXPECT_NEAR(gait.at("period").get<double>(), 0.7345, 5e-4);

  EXPECT_EQ(RunBinary("simulate '" + SourcePath("examples/compass_gait_rough.json") + "' --walkers 0",
                      &out, &err),
            2);
  EXPECT_TRUE(out.empty());
  EXPECT_NE(FirstLine(err).find("--walkers"), std::string::npos) << err;
}

}  // namespace
}  // namespace rlc
