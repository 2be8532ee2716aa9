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
#include <string>

#include "engine/core/model.h"

namespace rescan::store {

inline constexpr int kModelStoreVersion = 1;

// Also per object (optional on load): "attributes": the point attributes the geometry has, of
// ["normals", "colors", "radius", "class_id", "instance_id"]; the reference layout writes every field, so
// loading drops those not listed (absent: keep all). Unknown top-level or object fields are ignored.
//
// saveModel: throws InvalidArgument (before touching disk) when model.validate() fails, a placement pose
// is not rigid or finite, a score is not finite, or a geometry instance_id is 1024 or negative other than
// kNoInstance (the reference layout cannot store those); InvalidArgument from io::writePly (non-finite
// coordinates) and IoError for file-system failures, in which case `dir` is left as it was and no staging
// folder remains. Parent folders of `dir` are created.
// loadModel: throws IoError starting with the offending file (model.json or a geometry file) and the JSON
// path of the bad field, e.g. ".../model.json: objects[3].uid: missing field".
void saveModel(const TemporalModel& model, const std::filesystem::path& dir);
TemporalModel loadModel(const std::filesystem::path& dir);

// Where saveModel puts an object's geometry, relative to the store folder:
// "objects/<class name>.<uid>.ply" (characters other than [A-Za-z0-9_-] in the class name become '_').
std::string objectGeometryPath(const ClassTable& classes, const ObjectModel& object);

}  // namespace rescan::store
