// Segmentation transfer (Rescan section 3.5). Two Embree point indexes, one over the posed points of
// static structure and one over the posed points of dynamic objects, each queried with its own radius and
// the 70-degree normal test (the nearest *compatible* point wins, see NearestIndex). Unmoved objects keep
// their labels because their posed geometry lies exactly where it was: no label is re-derived from
// anything but the geometry at the pose (docs/reference.md, "Labels of unmoved objects").
#include "engine/transfer/transfer.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "engine/core/error.h"
#include "engine/points/plane_fit.h"
#include "engine/spatial/nearest_index.h"

namespace rescan::transfer {
namespace {

struct Posed {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<std::int32_t> uid;
  std::vector<std::int32_t> cls;
  bool all_normals = true;
};

void append(Posed& out, const ObjectModel& o, const Pose& pose) {
  const PointCloud& g = o.geometry;
  if (!g.hasNormals()) out.all_normals = false;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Vec3f p = pose.apply(g.positions[i]);
    if (!p.allFinite()) continue;
    out.positions.push_back(p);
    out.normals.push_back(g.hasNormals() ? pose.rotate(g.normals[i]) : Vec3f::Zero());
    out.uid.push_back(o.uid);
    out.cls.push_back(o.class_id);
  }
}

}  // namespace

std::vector<Placement> effectivePlacements(const TemporalModel& model, const Arrangement& arrangement, bool carry_static) {
  std::map<std::int32_t, Placement> by_uid;
  for (const auto& pl : arrangement.placements) {
    if (!model.find(pl.uid)) throw InvalidArgument("effectivePlacements: placement of uid " + std::to_string(pl.uid) + " which the model lacks");
    if (!by_uid.emplace(pl.uid, pl).second) throw InvalidArgument("effectivePlacements: uid " + std::to_string(pl.uid) + " placed twice");
  }
  if (carry_static) {
    for (const auto& o : model.objects) {
      if (!model.isStatic(o) || by_uid.count(o.uid)) continue;
      Placement pl;
      pl.uid = o.uid;
      pl.score = 1.0;
      for (auto it = model.arrangements.rbegin(); it != model.arrangements.rend(); ++it)
        if (const Placement* prev = it->find(o.uid)) {
          pl = *prev;
          break;
        }
      by_uid.emplace(o.uid, pl);
    }
  }
  std::vector<Placement> out;
  out.reserve(by_uid.size());
  for (auto& [uid, pl] : by_uid) out.push_back(pl);
  return out;
}

TransferResult transferLabels(const PointCloud& scan, const TemporalModel& model, const Arrangement& arrangement,
                              const TransferParams& params) {
  scan.validate("transferLabels scan");
  if (scan.empty()) throw InvalidArgument("transferLabels: empty scan");
  if (const auto bad = firstNonFinite(scan); bad >= 0)
    throw InvalidArgument("transferLabels: scan point " + std::to_string(bad) + " is not finite");
  for (const float r : {params.max_dist, params.static_max_dist})
    if (!(r > 0.f) || !std::isfinite(r)) throw InvalidArgument("transferLabels: radius must be finite and > 0, got " + std::to_string(r));
  if (!(params.static_fill_margin >= 0.f) || !std::isfinite(params.static_fill_margin) || !(params.static_fill_plane_dist >= 0.f) ||
      !std::isfinite(params.static_fill_plane_dist) || !(params.static_fill_max_rms >= 0.f) ||
      !(params.static_fill_normal_angle >= 0.f && params.static_fill_normal_angle <= 3.14159266f))
    throw InvalidArgument("transferLabels: bad static fill parameters (margin " + std::to_string(params.static_fill_margin) + ")");
  if (!(params.max_normal_angle >= 0.f && params.max_normal_angle <= 3.14159266f))
    throw InvalidArgument("transferLabels: max_normal_angle must be in [0, pi], got " + std::to_string(params.max_normal_angle));

  Posed stat, dyn;
  for (const Placement& pl : effectivePlacements(model, arrangement, params.carry_static)) {
    const ObjectModel* o = model.find(pl.uid);
    append(model.isStatic(*o) ? stat : dyn, *o, pl.pose);
  }
  const float min_cos = std::cos(params.max_normal_angle);
  const bool scan_normals = scan.hasNormals();
  auto query = [&](const Posed& src, float radius) {
    // An object without normals makes its whole index skip the normal test (rare: models carry normals).
    const spatial::NearestIndex index(src.positions, src.all_normals ? std::span<const Vec3f>(src.normals) : std::span<const Vec3f>());
    if (scan_normals && src.all_normals) return index.nearest(scan.positions, scan.normals, radius, min_cos);
    return index.nearest(scan.positions, radius);
  };
  const auto hs = query(stat, params.static_max_dist);
  const auto hd = query(dyn, params.max_dist);

  TransferResult res;
  const std::size_t n = scan.size();
  res.class_id.assign(n, 0);
  res.instance_id.assign(n, kNoInstance);
  res.distance.assign(n, std::numeric_limits<float>::infinity());
  res.confidence.assign(n, 1.f);
  for (std::size_t i = 0; i < n; ++i) {
    const bool use_dyn = hd[i].hit() && (!hs[i].hit() || hd[i].distance <= hs[i].distance);
    const bool use_stat = !use_dyn && hs[i].hit();
    if (!use_dyn && !use_stat) continue;
    const Posed& src = use_dyn ? dyn : stat;
    const spatial::NearestHit& h = use_dyn ? hd[i] : hs[i];
    const auto j = static_cast<std::size_t>(h.index);
    res.class_id[i] = src.cls[j];
    res.instance_id[i] = src.uid[j];
    res.distance[i] = h.distance;
    res.confidence[i] = 1.f - 0.5f * std::min(1.f, h.distance / (use_dyn ? params.max_dist : params.static_max_dist));
    ++res.labelled;
    if (use_stat) ++res.labelled_static;
  }

  // Static fill of the points left over (see TransferParams): planes of the planar static objects.
  if (params.static_fill_margin > 0.f && res.labelled < n) {
    struct Plane {
      Vec3d n;
      double d = 0.0;
      Aabb box;
      std::int32_t uid = 0, cls = 0;
    };
    std::vector<Plane> planes;
    std::size_t begin = 0;
    while (begin < stat.positions.size()) {
      std::size_t end = begin;
      while (end < stat.positions.size() && stat.uid[end] == stat.uid[begin]) ++end;
      const std::size_t count = end - begin;
      if (count >= params.static_fill_min_points) {
        const auto fit = points::fitPlane(std::span<const Vec3f>(stat.positions).subspan(begin, count),
                                          std::span<const Vec3f>(stat.normals).subspan(begin, count));
        if (fit && fit->rms <= params.static_fill_max_rms) {
          Plane pl;
          pl.n = fit->normal;
          pl.d = fit->offset;
          pl.box = fit->box;
          pl.box.min.array() -= params.static_fill_margin;
          pl.box.max.array() += params.static_fill_margin;
          pl.uid = stat.uid[begin];
          pl.cls = stat.cls[begin];
          planes.push_back(pl);
        }
      }
      begin = end;
    }
    const double fill_cos = std::cos(params.static_fill_normal_angle);
    for (std::size_t i = 0; i < n && !planes.empty(); ++i) {
      if (res.instance_id[i] != kNoInstance) continue;
      const Vec3d p = scan.positions[i].cast<double>();
      const Plane* best = nullptr;
      double best_d = params.static_fill_plane_dist;
      for (const Plane& pl : planes) {
        const double d = std::abs(pl.n.dot(p) - pl.d);
        if (d > best_d || !pl.box.contains(scan.positions[i])) continue;
        if (scan_normals && stat.all_normals && pl.n.dot(scan.normals[i].cast<double>()) < fill_cos) continue;
        if (best && d == best_d) continue;  // ties: the lower uid (planes are in uid order)
        best = &pl;
        best_d = d;
      }
      if (!best) continue;
      res.class_id[i] = best->cls;
      res.instance_id[i] = best->uid;
      res.distance[i] = static_cast<float>(best_d);
      res.confidence[i] = 0.5f;
      ++res.labelled;
      ++res.labelled_static;
      ++res.static_filled;
    }
  }
  return res;
}

std::vector<std::int32_t> classesOf(const TemporalModel& model, std::span<const std::int32_t> instance_ids) {
  std::vector<std::int32_t> out(instance_ids.size(), 0);
  std::map<std::int32_t, std::int32_t> cache;
  for (std::size_t i = 0; i < instance_ids.size(); ++i) {
    const std::int32_t uid = instance_ids[i];
    if (uid == kNoInstance) continue;
    auto it = cache.find(uid);
    if (it == cache.end()) {
      const ObjectModel* o = model.find(uid);
      if (!o) throw InvalidArgument("classesOf: uid " + std::to_string(uid) + " is not in the model");
      it = cache.emplace(uid, o->class_id).first;
    }
    out[i] = it->second;
  }
  return out;
}

}  // namespace rescan::transfer
