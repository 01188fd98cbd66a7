#pragma once
// A planar robot read from a URDF document (liburdfdom) instead of a link list: the planar subset,
// revolute (or continuous) joints about one common horizontal axis (+-x or +-y), joint frames
// turned only about that axis. The base link's absolute angle and the joint angles are the
// coordinates (angles relative to the parent); links attached by fixed joints become named points
// of their moving ancestor (their masses and inertias join it). Joints with an effort limit are
// actuated with torque limits [-effort, effort], unless listed as "unactuated". Anything outside
// the subset is refused naming the joint or link.
//
//   {"name": "planar_robot", "urdf": "<robot ...>", "base_coordinate": "torso",
//    "unactuated": [...], "stance_foot": ..., "swing_foot": ..., "relabel": ..., ...}

#include "common/json_reader.h"
#include "models/planar_robot.h"

namespace rlc {

// Reads "urdf", "base_coordinate" and "unactuated" from `root` into the links and actuators of `d`.
void ReadUrdfLinks(JsonObjectReader& root, PlanarRobotDescription* d);

}  // namespace rlc
