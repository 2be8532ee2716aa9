#pragma once
// poses.json: the proposal stage's output for inspection (`rescan propose`).
// { "format": "rescan-proposals", "version": 1, "device": "...", "seconds": s, "field_seconds": s,
//   "poses_scored": n, "point_pose_evaluations": n,
//   "objects": [{ "uid", "class", "class_name", "seconds",
//                 "candidates": [{"pose": [16 numbers, row-major 4x4, object -> scan], "x", "z", "yaw_deg",
//                                 "score", "from_history"}...],
//                 "stages": [{"stage", "poses_in", "poses_out", "points", "seconds"}...] }...] }
#include <string>

#include "engine/core/class_table.h"
#include "engine/propose/propose.h"

namespace rescan::propose {

std::string proposalJson(const ProposeResult& result, const ClassTable& classes);

}  // namespace rescan::propose
