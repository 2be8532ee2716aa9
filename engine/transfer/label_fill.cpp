// fillLabels (see label_fill.h).
#include "engine/transfer/label_fill.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"

namespace rescan::transfer {

namespace {

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

FillResult fillLabels(const PointCloud& scan, std::span<const std::uint8_t> is_static, const TemporalModel& model,
                      const Arrangement& arrangement, std::vector<std::int32_t>& instance, const FillParams& p) {
  const std::size_t n = scan.size();
  if (instance.size() != n)
    throw InvalidArgument("transfer::fillLabels: " + std::to_string(instance.size()) + " labels for " +
                          std::to_string(n) + " points");
  if (!is_static.empty() && is_static.size() != n)
    throw InvalidArgument("transfer::fillLabels: static mask of " + std::to_string(is_static.size()) + " for " +
                          std::to_string(n) + " points");
  if (!(p.static_radius > 0.f) || !(p.grow_link > 0.f) || !(p.grow_margin >= 0.f) || !(p.grow_below >= 0.f) ||
      !(p.grow_inside >= 0.f && p.grow_inside <= 1.f))
    throw InvalidArgument("transfer::fillLabels: radii must be positive, margins >= 0, grow_inside in [0, 1]");
  FillResult out;
  std::unordered_map<std::int32_t, const ObjectModel*> placed;
  std::unordered_map<std::int32_t, Pose> pose_of;
  for (const Placement& pl : arrangement.placements) {
    const ObjectModel* o = model.find(pl.uid);
    if (!o) throw InvalidArgument("transfer::fillLabels: unknown uid " + std::to_string(pl.uid));
    placed[pl.uid] = o;
    pose_of[pl.uid] = pl.pose;
  }
  auto isStaticUid = [&](std::int32_t uid) {
    const ObjectModel* o = model.find(uid);
    return o && model.isStatic(*o);
  };
  const std::vector<std::int32_t> before = instance;

  if (p.static_fill && !is_static.empty()) {
    std::vector<Vec3f> pts;
    std::vector<std::int32_t> lab;
    for (std::size_t i = 0; i < n; ++i)
      if (before[i] != kNoInstance && isStaticUid(before[i])) {
        pts.push_back(scan.positions[i]);
        lab.push_back(before[i]);
      }
    if (!pts.empty()) {
      const points::GridIndex index(pts, p.static_radius);
      std::vector<std::int32_t> fill(n, kNoInstance);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
        points::Neighbor nb;
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          if (before[i] == kNoInstance && is_static[i] && std::isfinite(scan.positions[i].x()) &&
              index.nearest(scan.positions[i], p.static_radius, nb))
            fill[i] = lab[nb.index];
      });
      for (std::size_t i = 0; i < n; ++i)
        if (fill[i] != kNoInstance) {
          instance[i] = fill[i];
          ++out.static_filled;
        }
    }
  }

  if (p.grow) {
    // Pieces of unlabelled, non-static points.
    std::vector<std::uint32_t> free_idx;
    for (std::size_t i = 0; i < n; ++i)
      if (instance[i] == kNoInstance && (is_static.empty() || !is_static[i]) && std::isfinite(scan.positions[i].x()))
        free_idx.push_back(static_cast<std::uint32_t>(i));
    std::vector<Vec3f> free_pts(free_idx.size());
    for (std::size_t j = 0; j < free_idx.size(); ++j) free_pts[j] = scan.positions[free_idx[j]];
    std::vector<Vec3f> dyn_pts;
    std::vector<std::int32_t> dyn_lab;
    for (std::size_t i = 0; i < n; ++i)
      if (before[i] != kNoInstance && !isStaticUid(before[i]) && placed.count(before[i])) {
        dyn_pts.push_back(scan.positions[i]);
        dyn_lab.push_back(before[i]);
      }
    if (!free_pts.empty() && !dyn_pts.empty()) {
      const points::GridIndex free_index(free_pts, p.grow_link);
      std::vector<std::uint32_t> parent(free_pts.size());
      std::iota(parent.begin(), parent.end(), 0u);
      std::vector<points::Neighbor> nbs;
      for (std::uint32_t j = 0; j < free_pts.size(); ++j) {
        free_index.radius(free_pts[j], p.grow_link, nbs);
        for (const auto& nb : nbs) {
          const std::uint32_t a = findRoot(parent, j), b = findRoot(parent, nb.index);
          if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
      }
      std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> pieces;
      for (std::uint32_t j = 0; j < free_pts.size(); ++j) pieces[findRoot(parent, j)].push_back(j);
      std::vector<std::uint32_t> roots;
      for (const auto& [r, v] : pieces) roots.push_back(r);
      std::sort(roots.begin(), roots.end());
      const points::GridIndex dyn_index(dyn_pts, p.grow_link);
      std::unordered_map<std::int32_t, Aabb> box_of;
      for (const auto& [uid, o] : placed)
        if (!model.isStatic(*o)) box_of[uid] = boundsOf(o->geometry.positions);
      for (const std::uint32_t r : roots) {
        const auto& piece = pieces[r];
        if (piece.size() > p.grow_max_points) continue;
        std::int32_t touched = kNoInstance;
        bool several = false;
        points::Neighbor nb;
        for (const std::uint32_t j : piece) {
          if (!dyn_index.nearest(free_pts[j], p.grow_link, nb)) continue;
          const std::int32_t uid = dyn_lab[nb.index];
          if (touched == kNoInstance) touched = uid;
          else if (uid != touched) several = true;
        }
        if (touched == kNoInstance || several) continue;
        const auto bit = box_of.find(touched);
        if (bit == box_of.end() || bit->second.empty()) continue;
        const Pose inv = pose_of[touched].inverse();
        Vec3f lo = bit->second.min - Vec3f::Constant(p.grow_margin);
        lo.y() -= p.grow_below;
        const Vec3f hi = bit->second.max + Vec3f::Constant(p.grow_margin);
        std::size_t inside = 0;
        for (const std::uint32_t j : piece) {
          const Vec3f q = inv.apply(free_pts[j]);
          inside += (q.array() >= lo.array()).all() && (q.array() <= hi.array()).all();
        }
        if (static_cast<double>(inside) < p.grow_inside * static_cast<double>(piece.size())) continue;
        for (const std::uint32_t j : piece) instance[free_idx[j]] = touched;
        out.grown += piece.size();
        ++out.pieces_grown;
      }
    }
  }
  return out;
}

}  // namespace rescan::transfer
