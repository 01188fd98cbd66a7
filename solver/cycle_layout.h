#pragma once
// The knot layout of the robust cycle program (DESIGN section 3) and a point of the program in
// plain numbers.
//
// Knots 0..N hold, in order, the projected knots p_n of the K samples (ordered by the phase of
// their post-impact states; the nominal's p0 among them), the body of the cycle, and the
// pre-impact knots c_n (ordered by impact time; c0 among them), each group on consecutive knots.
// The nominal terrain is always one of the samples (with probability 0 when the sample rule does
// not produce it), because its impact closes the cycle.

#include <vector>

#include <Eigen/Dense>

#include "solver/problem.h"

namespace rlc {

struct CycleSample {
  double value = 0.0;        // terrain, SI
  double probability = 0.0;
  bool nominal = false;
  int pre_impact_knot = 0;   // c_n
  int projected_knot = 0;    // p_n
};

struct CycleLayout {
  int knots = 0;  // N
  std::vector<CycleSample> samples;
  int nominal_sample = 0;
  int post_impact_knot() const { return samples[nominal_sample].projected_knot; }
  int pre_impact_knot() const { return samples[nominal_sample].pre_impact_knot; }
  int first_pre_impact_knot() const;
  // The knot where the guard's activation crosses zero (the compass gait's legs cross), or -1 when
  // the cycle needs none; the clearance constraints start there.
  int activation_knot = -1;
  int clearance_start = 0;
  // Segments whose cost-to-go is collocated (the Riccati equation holds): those before c0. After
  // c0 S is held at S(c0).
  bool collocates_cost_to_go(int segment) const { return segment < pre_impact_knot(); }
  // The terrain between the two samples whose projected knots, or whose pre-impact knots, bound
  // `segment` (SI, > 0), or 0 when the segment does not join two samples' knots: such a segment
  // lasts the time between two samples' projections or impacts, set by the terrain's spacing
  // rather than chosen for the mesh.
  double SampleGap(int segment) const;
};

// A point of the program: everything the decision variables hold, in plain numbers.
struct CycleIterate {
  std::vector<Eigen::VectorXd> x, u;         // knots 0..N
  std::vector<double> dt;                    // segments 0..N-1
  std::vector<Eigen::MatrixXd> S;            // knots 0..N, full symmetric
  std::vector<Eigen::VectorXd> x_mid;        // segments 0..N-1: the midpoint states
  std::vector<Eigen::MatrixXd> S_mid;        // segments 0..N-1 (read where S is collocated)
  std::vector<Eigen::VectorXd> post_impact;  // per sample
};

// gap / reference, or exactly 1 when the two agree to rounding, so that equally spaced samples
// keep the plain duration bounds (and the program its exact arithmetic).
double GapRatio(double gap, double reference);

// The samples of the problem's terrain, with the nominal added when missing, sorted by value;
// their knots unset.
std::vector<CycleSample> MakeSamples(const Problem& problem);

// Sets the midpoints of an iterate from its knots by the Hermite-Simpson midpoint rules (eq. 8 and
// eq. 13): x_m = (x_i + x_i+1)/2 + dt/8 (f_i - f_i+1), and the same for S with the Riccati rate
// up to c0 (S_m = S_i after it).
void SetMidpoints(const HybridModel& model, const LqrWeights& lqr, const CycleLayout& layout,
                  CycleIterate* iterate);

}  // namespace rlc
