// Appearance evidence for identity; see appearance.h.
#include "engine/arrange/appearance.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "engine/core/error.h"

#include "engine/points/grid_index.h"

namespace rescan::arrange {

namespace {

Vec3f unitRgb(const Rgb& c) { return Vec3f(float(c[0]), float(c[1]), float(c[2])) / 255.f; }

}  // namespace

Appearance::Appearance(const PointCloud& scan, const PointCloud* previous_segmented, const AppearanceParams& params,
                       const TemporalModel* model)
    : params_(params) {
  if (!scan.hasColors() || !previous_segmented || !previous_segmented->hasColors() || !previous_segmented->hasInstances())
    return;
  scan_ = &scan;
  index_ = std::make_unique<points::GridIndex>(points::GridIndex::forNearest(scan.positions, std::max(params.radius, 1e-3f)));
  std::map<std::int32_t, std::pair<Vec3d, std::size_t>> sums;
  for (std::size_t i = 0; i < previous_segmented->size(); ++i) {
    const std::int32_t uid = previous_segmented->instance_id[i];
    if (uid == kNoInstance) continue;
    auto& [sum, n] = sums[uid];
    if (n == 0) sum = Vec3d::Zero();
    sum += unitRgb(previous_segmented->colors[i]).cast<double>();
    ++n;
  }
  for (const auto& [uid, s] : sums)
    if (s.second >= params.min_points) reference_[uid] = (s.first / double(s.second)).cast<float>();
  if (model)
    for (const ObjectModel& o : model->objects) {
      if (reference_.count(o.uid) || !o.geometry.hasColors() || o.geometry.size() < params.min_points) continue;
      Vec3d sum = Vec3d::Zero();
      for (const Rgb& c : o.geometry.colors) sum += unitRgb(c).cast<double>();
      reference_[o.uid] = (sum / double(o.geometry.size())).cast<float>();
    }
}

Appearance::~Appearance() = default;

std::optional<Vec3f> Appearance::reference(std::int32_t uid) const {
  const auto it = reference_.find(uid);
  if (it == reference_.end()) return std::nullopt;
  return it->second;
}

std::optional<Vec3f> Appearance::at(const ObjectModel& object, const Pose& pose) const {
  if (!scan_ || object.geometry.empty()) return std::nullopt;
  const auto& pts = object.geometry.positions;
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / std::max<std::size_t>(1, params_.max_samples));
  Vec3d sum = Vec3d::Zero();
  std::size_t n = 0;
  points::Neighbor nb;
  for (std::size_t i = 0; i < pts.size(); i += stride)
    if (index_->nearest(pose.apply(pts[i]), params_.radius, nb)) {
      sum += unitRgb(scan_->colors[nb.index]).cast<double>();
      ++n;
    }
  if (n < params_.min_points) return std::nullopt;
  return (sum / double(n)).cast<float>();
}

std::optional<double> Appearance::off(const ObjectModel& object, const Pose& pose) const {
  const std::optional<Vec3f> ref = reference(object.uid);
  if (!ref) return std::nullopt;
  const std::optional<Vec3f> shown = at(object, pose);
  if (!shown) return std::nullopt;
  return static_cast<double>((*shown - *ref).norm());
}

ProposalSet weighByColour(const ProposalSet& proposals, const TemporalModel& model, const Appearance& appearance,
                          const ColourScoreParams& params) {
  if (!(params.noise >= 0.0) || !(params.weight >= 0.0) || !std::isfinite(params.noise) || !std::isfinite(params.weight))
    throw InvalidArgument("weighByColour: noise and weight must be finite and >= 0");
  ProposalSet out = proposals;
  if (!params.enabled) return out;
  std::vector<const ObjectModel*> objects;
  for (const ObjectProposals& op : out.objects) {
    objects.push_back(model.find(op.uid));
    if (!objects.back()) throw InvalidArgument("weighByColour: a proposal of uid " + std::to_string(op.uid) + ", which the model lacks");
  }
  // Each object's candidates on their own: in parallel, the same result on any schedule.
  tbb::parallel_for(std::size_t{0}, out.objects.size(), [&](std::size_t k) {
    ObjectProposals& op = out.objects[k];
    const ObjectModel* o = objects[k];
    for (PoseCandidate& c : op.candidates)
      if (const std::optional<double> off = appearance.off(*o, c.pose); off && *off > params.noise)
        c.score *= std::max(0.0, 1.0 - params.weight * (*off - params.noise));
    std::stable_sort(op.candidates.begin(), op.candidates.end(), [](const PoseCandidate& a, const PoseCandidate& b) { return a.score > b.score; });
  });
  return out;
}

}  // namespace rescan::arrange
