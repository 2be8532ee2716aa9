#pragma once
// Building the first temporal model M_0 from a segmented first scan S_0 (Rescan section 3;
// docs/stages.md, "Scene representation and the first model").
#include <cstdint>
#include <set>
#include <string>

#include "engine/core/model.h"

namespace rescan::store {

struct InitParams {
  StaticClassSet static_classes = defaultStaticClasses();
  ClassTable classes = ClassTable::nyu40();
  std::size_t min_points = 1;   // instances with fewer points are dropped (reported in the result)
};

struct InitResult {
  TemporalModel model;          // one object per instance, arrangement for step 0
  std::size_t dropped_instances = 0;     // fewer than min_points
  std::size_t unassigned_points = 0;     // points without an instance
  std::size_t mixed_class_instances = 0; // instances whose points disagree on class (majority taken)
  std::set<std::int32_t> unknown_classes; // class ids of points that params.classes does not list (each once)
  bool normals_estimated = false;         // the scan had no normals: estimated on the whole scan (points/normals.h)
};

// One object per instance id of `scan` (which must have class_id and instance_id; InvalidArgument
// otherwise, and for anything TemporalModel::validate refuses: a negative class id, an instance id above
// the largest uid; the message names `scan_name`). Object uid = instance id; class = majority class of its points (ties: smallest id).
// Dynamic objects: geometry translated so its x-z centroid is at the origin (height kept), placed at
// Pose::floor(cx, cz, 0). Static objects: geometry kept in scan coordinates, placed at identity.
// Placement score 1. Arrangement step 0, scan = `scan_name`.
InitResult initModel(const PointCloud& scan, const std::string& scan_name, const InitParams& params = {});

}  // namespace rescan::store
