#pragma once
// Appearance evidence for identity (docs/arrangement.md, "Lookalikes"): the colour an object showed in the
// previous segmented scan, and the colour the new scan shows where a pose would put it. Two lookalikes of one
// class (two bins, two night stands) that swapped places fit each other's old place almost as well as their
// own, so the pose score alone cannot tell a swap from "nothing moved"; their colours can.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>

#include "engine/core/math.h"
#include "engine/core/model.h"
#include "engine/core/point_cloud.h"

namespace rescan::points {
class GridIndex;
}

namespace rescan::arrange {

struct AppearanceParams {
  float radius = 0.04f;            // metres: a posed object point sees the scan points this close
  std::size_t max_samples = 400;   // object points looked at per pose (every n-th)
  std::size_t min_points = 20;     // fewer scan points seen, or in the reference: no colour
};

// Mean colours (RGB in [0, 1]) of scan points; built once per step.
class Appearance {
 public:
  // `scan`: the new scan (positions and colours); `previous_segmented`: the previous step's segmented scan
  // with colours and instance labels (optional). Either without colours: no evidence (every query empty).
  // `model` (optional): an object the previous scan did not show (hidden, or out of view) takes the mean
  // colour of its model's geometry as its reference, when that has colours (fused from earlier scans; the
  // step brings every scan into one colour balance first, docs/stages.md "Colour balance").
  Appearance(const PointCloud& scan, const PointCloud* previous_segmented, const AppearanceParams& params = {},
             const TemporalModel* model = nullptr);
  ~Appearance();
  Appearance(const Appearance&) = delete;
  Appearance& operator=(const Appearance&) = delete;

  // The mean colour of uid's points in the previous segmented scan, if it had enough; else that of its
  // model's geometry (with a model given).
  std::optional<Vec3f> reference(std::int32_t uid) const;
  // The mean colour of the new scan's points near `object`'s geometry at `pose`, if it sees enough.
  std::optional<Vec3f> at(const ObjectModel& object, const Pose& pose) const;
  // How far (mean RGB in [0, 1], Euclidean) the colour `at(object, pose)` shows is from
  // `reference(object.uid)`; none without either.
  std::optional<double> off(const ObjectModel& object, const Pose& pose) const;

 private:
  const PointCloud* scan_ = nullptr;
  AppearanceParams params_;
  std::unique_ptr<points::GridIndex> index_;
  std::map<std::int32_t, Vec3f> reference_;
};

}  // namespace rescan::arrange
