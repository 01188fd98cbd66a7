#pragma once
// Tools to study a cycle (`rlc analyze`): the closed- and open-loop return maps' eigenvalues at the
// nominal post-impact state, the range of constant terrain the tracked walker survives, where and
// how walkers fall on the problem's random terrain, and the mean first-passage time (Byl and
// Tedrake's measure of metastable walking) with a confidence interval.

#include <complex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/problem.h"
#include "solver/simulator.h"
#include "solver/tape.h"

namespace rlc {

struct AnalysisOptions {
  TrackingIndex index = TrackingIndex::kTime;
  int walkers = 20;            // Monte Carlo on the problem's terrain
  int steps = 1000;            // per walker
  std::uint64_t seed = 1;
  int threads = 0;
  int constant_steps = 200;    // steps per constant-terrain walk
  double constant_step = 0.0;  // grid spacing of the constant terrain (SI); 0: the range's width / 20
  double finite_difference_step = 1e-6;
};

struct ReturnMapEigen {
  std::vector<std::complex<double>> eigenvalues;  // by decreasing modulus
  std::string error;                              // set when the map could not be evaluated
};

struct MeanFirstPassage {
  int falls = 0;
  long long steps = 0;          // all steps taken (survivors count their full runs: censored)
  double estimate = 0.0;        // steps / falls; +inf with no falls
  double lower = 0.0, upper = 0.0;  // 95 % interval (exact, chi-square on the Poisson count of falls)
};

struct CycleAnalysis {
  ReturnMapEigen closed_loop, open_loop;
  std::vector<double> constant_terrain;  // SI
  std::vector<int> constant_steps;       // steps walked on each (== constant_steps when it survives)
  double survived_low = 0.0, survived_high = 0.0;  // the contiguous surviving range around the nominal
  bool nominal_survives = false;
  SimulationReport monte_carlo;
  MeanFirstPassage mfpt;
};

// The return map x+ -> x+' on the nominal terrain under the tracking controller (or the tape's
// input alone), differentiated by central differences. Never throws: a failed step sets `error`.
ReturnMapEigen ReturnMapEigenvalues(const HybridModel& model, const Tape& tape, const Eigen::MatrixXd& R,
                                    double nominal_terrain, TrackingIndex index, bool feedback,
                                    double step = 1e-6);

// Geometric failure model with censoring: falls ~ Poisson(steps / MFPT).
MeanFirstPassage EstimateMeanFirstPassage(const SimulationReport& report);

CycleAnalysis AnalyzeCycle(const Problem& problem, const Tape& tape, const AnalysisOptions& options);

nlohmann::json CycleAnalysisJson(const CycleAnalysis& analysis, const Problem& problem,
                                 const AnalysisOptions& options);

}  // namespace rlc
