#pragma once
// The deadbeat reference of the SLIP runner (Ernst, Geyer and Blickhan): for a nominal apex and
// each ground height h, the touchdown angle that returns the same apex, found by root finding on
// the apex-to-apex map; with the time since the apex at which the foot meets that ground, the
// pairs form the time law alpha(t) that meets any ground height at its deadbeat angle. And the
// comparison of a solved robust cycle's leg-angle law against it (the paper's Fig. 7).

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/slip.h"
#include "solver/reference_law.h"
#include "solver/tape.h"

namespace rlc {

struct DeadbeatPoint {
  double height = 0.0;           // ground, m
  double angle = 0.0;            // angle of attack, rad
  double time_since_apex = 0.0;  // s, when the foot meets that ground
};

struct DeadbeatLaw {
  Slip::Apex apex;
  std::vector<DeadbeatPoint> points;  // by increasing time since the apex (decreasing height)
  // The law's angle at a time since the apex, interpolated linearly between points. Throws
  // std::out_of_range outside the law's times.
  double AngleAt(double time_since_apex) const;
};

// The law for ground heights from `low` to `high` at `count` equally spaced points (count >= 2),
// continued from the nominal ground `nominal` so that each root is the neighbour of the last.
// Throws std::runtime_error naming the height where no angle returns the apex.
DeadbeatLaw ComputeDeadbeatLaw(const Slip& model, const Slip::Apex& apex, double nominal, double low,
                               double high, int count);

nlohmann::json DeadbeatLawJson(const DeadbeatLaw& law);

// The apex of a SLIP tape's nominal flight, read off its post-impact knot.
Slip::Apex TapeApex(const Slip& model, const Tape& tape);

// A solved cycle's open-loop law against the deadbeat law of its own apex, over the ground
// heights [low, high]: the tape's angle at each time since the apex, the deadbeat angle there, and
// the largest difference.
struct DeadbeatComparison {
  DeadbeatLaw law;
  std::vector<double> time_since_apex, optimised_angle, deadbeat_angle;
  double max_difference = 0.0;  // rad
};
DeadbeatComparison CompareWithDeadbeat(const Slip& model, const Tape& tape, double nominal, double low,
                                       double high, int count = 41);
nlohmann::json DeadbeatComparisonJson(const DeadbeatComparison& comparison);

// The SLIP's entry in ReferenceLaws(): "deadbeat", the law of the nominal apex (its apex_height and
// apex_speed parameters) and a solved tape against the law of its own apex (the paper's Fig. 7).
ReferenceLaw SlipDeadbeatLaw();

}  // namespace rlc
