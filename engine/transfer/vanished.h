#pragma once
// Objects that are gone although the arrangement kept them (docs/transfer.md, "Vanished"). The arrangement's
// hysteresis keeps a small object at its place when its weak evidence there still beats leaving it out; the
// segmentation then gives it next to none of the scan's points, because the scan's points around its place
// (the desk top it stood on, the floor it hid) are nearer to the objects they belong to. An object that had
// at least `min_points` points in the previous segmented scan and keeps under `max_fraction` of them, at a
// place the scan saw (at least `seen_fraction` of the points the previous scan had of other objects within
// `shell` of its posed model, and at least `min_points` of them), is gone: the step leaves it out of the
// arrangement (reported disappeared). A place the scan did not see (a wedge or disc missing from the rescan,
// nothing around the object either) is no evidence: the object stays.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/model.h"
#include "engine/core/point_cloud.h"

namespace rescan::transfer {

struct VanishParams {
  bool enabled = true;           // off: every placed object stays placed, whatever its points
  double max_fraction = 0.1;     // an object keeping under this fraction of its previous points ...
  std::size_t min_points = 20;   // ... of at least this many, at a place seen by at least this many points
  float shell = 0.10f;           // metres: points this close to the posed model are its place's points
  double seen_fraction = 0.5;    // the place was seen: this fraction of the previous scan's other points there
};

struct VanishedObject {
  std::int32_t uid = 0;
  std::size_t before = 0;         // its points in the previous segmented scan
  std::size_t now = 0;            // its points in the new segmentation
  std::size_t around_before = 0;  // previous scan's points of other objects (or none) within shell of its posed model
  std::size_t around_now = 0;     // the new scan's points of other objects (or none) there
};

struct VanishResult {
  std::vector<VanishedObject> vanished;  // by uid
};

// `arrangement`: the step's chosen arrangement; `instance`: the new scan's instance labels (one per point of
// `scan`); `previous`: the previous segmented scan (instance labels required). Static objects, objects the
// previous scan did not label and objects the model lacks are never vanished. Throws InvalidArgument for
// mismatched sizes, a previous scan without instance labels or bad parameters.
VanishResult findVanished(const TemporalModel& model, const Arrangement& arrangement, const PointCloud& scan,
                          std::span<const std::int32_t> instance, const PointCloud& previous, const VanishParams& params = {});

}  // namespace rescan::transfer
