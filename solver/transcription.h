#pragma once
// The decision variables of the robust cycle program and where each lives: the state, input and
// cost-to-go at a knot, a segment's midpoint state and cost-to-go, a segment's duration, a
// sample's post-impact state, the worst case's epigraph variable. Blocks are given these named
// groups (Drake's state(k), input(k), timestep(i)); Pack and Unpack use the same accessors.
//
// Variables carry their typical magnitudes (states 1, inputs their limit, durations the longest
// allowed, S the larger of 1 and Q's largest entry), by which the program Ipopt sees is scaled.

#include "solver/cycle_layout.h"
#include "solver/nlp.h"
#include "solver/problem.h"

namespace rlc {

class Transcription {
 public:
  // Adds the variable sets to `nlp`, with their bounds (input limits with headroom, the pinned
  // states at the initial guess's values, duration limits, S's diagonal >= 0).
  Transcription(const Problem& problem, const CycleLayout& layout, const CycleIterate& initial, NlpProblem* nlp);

  int knots() const { return layout_.knots; }
  VariableGroup state(int knot) const { return Group(x_, nx_, knot); }
  VariableGroup input(int knot) const { return Group(u_, nu_, knot); }
  VariableGroup cost_to_go(int knot) const { return Group(S_, ns_, knot); }
  VariableGroup midpoint_state(int segment) const { return Group(x_mid_, nx_, segment); }
  // Only for segments where the cost-to-go is collocated (CycleLayout::collocates_cost_to_go).
  VariableGroup midpoint_cost_to_go(int segment) const;
  VariableGroup duration(int segment) const { return {dt_.offset + duration_of_segment_.at(segment), 1}; }
  VariableGroup post_impact(int sample) const { return Group(post_, nx_, sample); }
  // Empty unless the objective is the worst case.
  VariableGroup worst_case_bound() const { return {epigraph_.offset, epigraph_.size}; }
  // The typical magnitude of S (the cost-to-go rows are scaled by it).
  double cost_to_go_scale() const { return S_.scale; }
  double duration_scale() const { return dt_.scale; }
  // The shortest `segment` may last: min_duration, scaled down between two samples' events by
  // their terrain gap over the largest such gap (a sample close to the added nominal).
  double min_duration(int segment) const { return min_duration_[duration_of_segment_.at(segment)]; }

  Eigen::VectorXd Pack(const CycleIterate& iterate) const;
  CycleIterate Unpack(const Eigen::VectorXd& z) const;

 private:
  static VariableGroup Group(const VariableSet& set, int size, int index) { return {set.offset + size * index, size}; }

  const Problem& problem_;
  CycleLayout layout_;
  int nx_, nu_, ns_;
  std::vector<int> duration_of_segment_;   // segment -> its duration variable (shared with uniform_body)
  Eigen::VectorXd min_duration_;            // per duration variable
  std::vector<int> s_mid_of_segment_;      // segment -> its midpoint S group, or -1
  VariableSet x_, u_, x_mid_, dt_, S_, S_mid_, post_, epigraph_;
};

}  // namespace rlc
