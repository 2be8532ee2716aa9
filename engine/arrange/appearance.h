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
#include "engine/core/proposal.h"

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

// Colour in the pose scores (docs/arrangement.md, "Colour in the scores"): a candidate pose at which the
// scan shows another colour than the object's own explains the scan with another object's points. Its score
// is multiplied by max(0, 1 - weight x (off - noise)) where `off` (Appearance::off) exceeds `noise`, so the
// arrangement and every pass after it weigh shape and colour together. A candidate without colour evidence
// (no reference, too few scan points there) keeps its score.
struct ColourScoreParams {
  bool enabled = true;
  double noise = 0.10;   // mean RGB in [0, 1], Euclidean: differences up to this cost nothing (a rescan's
                         //   white balance and a partial view shift the mean by a few hundredths)
  double weight = 1.5;   // score lost per unit of colour difference beyond `noise` (0.3 beyond: 45 %)
};

// `proposals` with each candidate's score weighed by its colour agreement, each object's candidates again
// best first (stable: equal scores keep their order). Deterministic. Throws InvalidArgument for a negative
// noise or weight, or a proposal of an object the model lacks.
ProposalSet weighByColour(const ProposalSet& proposals, const TemporalModel& model, const Appearance& appearance,
                          const ColourScoreParams& params = {});

}  // namespace rescan::arrange
