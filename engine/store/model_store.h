#pragma once
// The model store: a folder holding a TemporalModel.
//   <store>/model.json
//     { "format": "rescan-model", "version": 1,
//       "classes": [{"id", "name", "color": [r,g,b]}...], "static_classes": [ids...],
//       "objects": [{"uid", "class", "geometry": "objects/<class>.<uid>.ply", "points"}...],
//       "arrangements": [{"step", "scan", "placements": [{"uid", "pose": [16 numbers, row-major 4x4], "score"}]}] }
//   <store>/objects/<class name>.<uid>.ply  object geometry, object frame, reference PLY layout
// Writing stages the complete store in a sibling folder and swaps it into place, so an interrupted write
// leaves the previous store intact. Loading validates everything and names the file and the problem.
// Round trip is exact (poses as shortest round-trip decimal, geometry as binary floats).
#include <filesystem>

#include "engine/core/model.h"

namespace rescan::store {

inline constexpr int kModelStoreVersion = 1;

void saveModel(const TemporalModel& model, const std::filesystem::path& dir);
TemporalModel loadModel(const std::filesystem::path& dir);

}  // namespace rescan::store
