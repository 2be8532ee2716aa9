#include "engine/transfer/vanished.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"

namespace rescan::transfer {
namespace {

// Points of `cloud` within `shell` of the indexed posed model, and among them those labelled `uid`.
struct Near {
  std::size_t all = 0, own = 0;
};

Near countNear(const points::GridIndex& index, const Aabb& box, const PointCloud& cloud,
               std::span<const std::int32_t> labels, std::int32_t uid, float shell) {
  Near n;
  points::Neighbor nb;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3f& p = cloud.positions[i];
    if (!box.contains(p) || !index.nearest(p, shell, nb)) continue;
    ++n.all;
    n.own += labels[i] == uid;
  }
  return n;
}


}  // namespace

VanishResult findVanished(const TemporalModel& model, const Arrangement& arrangement, const PointCloud& scan,
                          std::span<const std::int32_t> instance, const PointCloud& previous, const VanishParams& params) {
  if (instance.size() != scan.size())
    throw InvalidArgument("transfer::findVanished: " + std::to_string(instance.size()) + " labels for " +
                          std::to_string(scan.size()) + " points");
  if (!previous.hasInstances()) throw InvalidArgument("transfer::findVanished: the previous scan has no instance labels");
  if (!(params.max_fraction >= 0.0 && params.max_fraction <= 1.0) || !(params.shell > 0.f) || !std::isfinite(params.shell) ||
      !(params.seen_fraction >= 0.0))
    throw InvalidArgument("transfer::findVanished: max_fraction must be in [0, 1], shell finite and > 0, seen_fraction >= 0");
  VanishResult out;
  if (!params.enabled) return out;
  std::unordered_map<std::int32_t, std::size_t> before_of, now_of;
  for (const std::int32_t id : previous.instance_id) ++before_of[id];
  for (const std::int32_t id : instance) ++now_of[id];

  for (const Placement& pl : arrangement.placements) {
    const ObjectModel* obj = model.find(pl.uid);
    if (!obj || model.isStatic(*obj) || obj->geometry.empty()) continue;
    const std::size_t before = before_of[pl.uid];
    const std::size_t now = now_of[pl.uid];
    if (before < params.min_points || static_cast<double>(now) >= params.max_fraction * static_cast<double>(before))
      continue;
    // Its place: within `shell` of its model at the chosen pose.
    const PointCloud posed = transformed(obj->geometry, pl.pose);
    const auto index = points::GridIndex::forNearest(posed.positions, params.shell);
    Aabb box = bounds(posed);
    box.min.array() -= params.shell;
    box.max.array() += params.shell;
    const Near was = countNear(index, box, previous, previous.instance_id, pl.uid, params.shell);
    const Near is = countNear(index, box, scan, instance, pl.uid, params.shell);
    const std::size_t around_before = was.all - was.own, around_now = is.all - is.own;
    if (around_now < params.min_points ||
        static_cast<double>(around_now) < params.seen_fraction * static_cast<double>(around_before))
      continue;  // the scan did not see the place: no evidence either way
    out.vanished.push_back({.uid = pl.uid, .before = before, .now = now, .around_before = around_before,
                            .around_now = around_now});
  }
  std::sort(out.vanished.begin(), out.vanished.end(), [](const VanishedObject& a, const VanishedObject& b) { return a.uid < b.uid; });
  return out;
}

}  // namespace rescan::transfer
