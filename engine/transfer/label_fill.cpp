// fillLabels (see label_fill.h).
#include "engine/transfer/label_fill.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <unordered_map>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"
#include "engine/points/plane_fit.h"
#include "engine/transfer/reidentify.h"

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
      !(p.grow_inside >= 0.f && p.grow_inside <= 1.f) || !(p.skin_depth >= 0.f) || !(p.skin_max_rms >= 0.f) ||
      !(p.skin_behind >= 0.f && p.skin_behind <= 1.f))
    throw InvalidArgument("transfer::fillLabels: radii must be positive, margins, skin_depth and skin_max_rms >= 0, "
                          "grow_inside and skin_behind in [0, 1]");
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
  // Static furniture (a cabinet, a bookshelf: every side of its model's bounds at least
  // grow_static_min_extent) grows like a dynamic object; walls, floor and flat things on them do not.
  std::unordered_map<std::int32_t, bool> grows_of;  // by placed uid
  for (const auto& [uid, o] : placed) {
    bool g = !model.isStatic(*o);
    if (!g && p.grow_static_min_extent > 0.f && !o->geometry.empty()) {
      const Aabb b = boundsOf(o->geometry.positions);
      g = ((b.max - b.min).array() >= p.grow_static_min_extent).all();
    }
    grows_of[uid] = g;
  }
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
      const auto index = points::GridIndex::forNearest(pts, p.static_radius);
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

  // Planes of the planar static objects, from their points labelled in this scan (skin; uid order), and
  // those points, which a piece must touch.
  struct SkinPlane {
    std::int32_t uid = 0;
    points::FittedPlane plane;
    Aabb box;  // the points' bounds grown by grow_margin
  };
  std::vector<SkinPlane> planes;
  std::vector<Vec3f> skin_pts;
  std::vector<std::int32_t> skin_lab;
  if (p.grow && p.skin && scan.hasNormals()) {
    std::map<std::int32_t, std::pair<std::vector<Vec3f>, std::vector<Vec3f>>> of_uid;  // positions, normals
    for (std::size_t i = 0; i < n; ++i)
      if (before[i] != kNoInstance && isStaticUid(before[i]) && std::isfinite(scan.positions[i].x())) {
        auto& [pos, nrm] = of_uid[before[i]];
        pos.push_back(scan.positions[i]);
        nrm.push_back(scan.normals[i]);
      }
    for (const auto& [uid, pn] : of_uid) {
      if (pn.first.size() < p.skin_min_points) continue;
      const auto fit = points::fitPlane(pn.first, pn.second);
      if (!fit || !(fit->rms <= p.skin_max_rms)) continue;
      SkinPlane sp{.uid = uid, .plane = *fit, .box = fit->box};
      sp.box.min.array() -= p.grow_margin;
      sp.box.max.array() += p.grow_margin;
      planes.push_back(sp);
    }
    for (std::size_t i = 0; i < n && !planes.empty(); ++i)
      if (before[i] != kNoInstance && std::isfinite(scan.positions[i].x()) &&
          std::any_of(planes.begin(), planes.end(), [&](const SkinPlane& sp) { return sp.uid == before[i]; })) {
        skin_pts.push_back(scan.positions[i]);
        skin_lab.push_back(before[i]);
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
      if (const auto g = before[i] != kNoInstance ? grows_of.find(before[i]) : grows_of.end(); g != grows_of.end() && g->second) {
        dyn_pts.push_back(scan.positions[i]);
        dyn_lab.push_back(before[i]);
      }
    if (!free_pts.empty() && (!dyn_pts.empty() || !planes.empty())) {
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
      const auto dyn_index = points::GridIndex::forNearest(dyn_pts, p.grow_link);
      const auto skin_index = points::GridIndex::forNearest(skin_pts, p.grow_link);
      std::unordered_map<std::int32_t, Aabb> box_of;
      std::unordered_map<std::int32_t, Pose> inverse_of;  // scan frame -> object frame
      for (const auto& [uid, o] : placed)
        if (grows_of.at(uid)) {
          box_of[uid] = boundsOf(o->geometry.positions);
          inverse_of[uid] = pose_of[uid].inverse();
        }
      // The largest model of each class (component-wise over the extents of its dynamic objects' models).
      std::unordered_map<std::int32_t, Vec3f> class_size;
      if (p.grow_class_slack > 0.f)
        for (const ObjectModel& o : model.objects) {
          if (model.isStatic(o) || o.geometry.empty()) continue;
          const Vec3f e = yawInvariantExtents(o.geometry.positions);
          const auto [it, fresh] = class_size.try_emplace(o.class_id, e);
          if (!fresh) it->second = it->second.cwiseMax(e);
        }
      // The piece with the touched object's posed model no larger than its class's largest model.
      const auto fitsClass = [&](std::int32_t uid, const std::vector<std::uint32_t>& piece) {
        const ObjectModel& o = *placed.at(uid);
        const auto cs = class_size.find(o.class_id);
        if (cs == class_size.end()) return false;
        std::vector<Vec3f> all;
        all.reserve(o.geometry.size() + piece.size());
        for (const Vec3f& q : o.geometry.positions) all.push_back(pose_of[uid].apply(q));
        for (const std::uint32_t j : piece) all.push_back(free_pts[j]);
        return (yawInvariantExtents(all).array() <= cs->second.array() + p.grow_class_slack).all();
      };
      // The labels of the indexed points the piece touches (one of its points within grow_link), each once.
      const auto touchedBy = [&](const points::GridIndex& index, const std::vector<std::int32_t>& labels,
                                 const std::vector<std::uint32_t>& piece) {
        std::vector<std::int32_t> touching;
        points::Neighbor nb;
        for (const std::uint32_t j : piece)
          if (index.nearest(free_pts[j], p.grow_link, nb) &&
              std::find(touching.begin(), touching.end(), labels[nb.index]) == touching.end())
            touching.push_back(labels[nb.index]);
        return touching;
      };
      // Grows the piece, or parts of it, into the dynamic objects (and static furniture) it touches; false
      // when no part grew.
      const auto growPiece = [&](const std::vector<std::uint32_t>& piece) {
        std::vector<std::int32_t> touching = touchedBy(dyn_index, dyn_lab, piece);
        std::sort(touching.begin(), touching.end());
        // The piece is part of the one touched object it fits: inside its grown box, or with it no larger
        // than its class (a bag on a desk touches the desk too, but does not fit it).
        const auto fits = [&](std::int32_t uid, const std::vector<std::uint32_t>& part) {
          const auto bit = box_of.find(uid);
          if (bit == box_of.end() || bit->second.empty()) return false;
          const Pose& inv = inverse_of.at(uid);
          Vec3f lo = bit->second.min - Vec3f::Constant(p.grow_margin);
          lo.y() -= p.grow_below;
          const Vec3f hi = bit->second.max + Vec3f::Constant(p.grow_margin);
          std::size_t inside = 0;
          for (const std::uint32_t j : part) {
            const Vec3f q = inv.apply(free_pts[j]);
            inside += (q.array() >= lo.array()).all() && (q.array() <= hi.array()).all();
          }
          return static_cast<double>(inside) >= p.grow_inside * static_cast<double>(part.size()) || fitsClass(uid, part);
        };
        const auto grow = [&](const std::vector<std::uint32_t>& part, std::int32_t uid) {
          for (const std::uint32_t j : part) instance[free_idx[j]] = uid;
          out.grown += part.size();
          ++out.pieces_grown;
        };
        std::int32_t touched = kNoInstance;
        bool several = false;
        for (const std::int32_t uid : touching)
          if (fits(uid, piece)) {
            several = several || touched != kNoInstance;
            touched = uid;
          }
        if (touched != kNoInstance && !several) {
          grow(piece, touched);
          return true;
        }
        if (touching.size() < 2 || several) return false;
        // Several objects touch the piece and it fits none whole (the parts of a bag and of the desk under
        // it that their models lack, joined): each point goes to the touching object whose posed model box
        // is nearest (signed distance: inside, the depth below the nearest face counts negative; ties by the
        // lower uid), and each part that fits its object takes its label.
        std::unordered_map<std::uint32_t, std::int32_t> owner;
        for (const std::uint32_t j : piece) {
          double best = std::numeric_limits<double>::infinity();
          for (const std::int32_t uid : touching) {
            const auto bit = box_of.find(uid);
            if (bit == box_of.end() || bit->second.empty()) continue;
            const Vec3f q = inverse_of.at(uid).apply(free_pts[j]);
            const Vec3f below = bit->second.min - q, above = q - bit->second.max;
            const Vec3f off = below.cwiseMax(above);  // per axis: > 0 outside that slab
            const double d = (off.array() > 0.f).any() ? double(off.cwiseMax(0.f).norm()) : double(off.maxCoeff());
            if (d < best) {
              best = d;
              owner[j] = uid;
            }
          }
        }
        bool any = false;
        for (const std::int32_t uid : touching) {
          std::vector<std::uint32_t> part;
          for (const std::uint32_t j : piece)
            if (const auto o = owner.find(j); o != owner.end() && o->second == uid) part.push_back(j);
          if (!part.empty() && fits(uid, part)) {
            grow(part, uid);
            any = true;
          }
        }
        return any;
      };
      // Labels the piece as the surface noise of the planar static objects it touches (FillParams::skin):
      // each of its points within skin_depth goes to the nearest plane that takes the piece.
      const auto skinPiece = [&](const std::vector<std::uint32_t>& piece) {
        if (planes.empty()) return;
        const std::vector<std::int32_t> touching = touchedBy(skin_index, skin_lab, piece);
        std::vector<const SkinPlane*> taking;
        const double size = static_cast<double>(piece.size());
        for (const SkinPlane& sp : planes) {
          if (std::find(touching.begin(), touching.end(), sp.uid) == touching.end()) continue;
          std::size_t band = 0, behind = 0, inside = 0;
          for (const std::uint32_t j : piece) {
            const double d = sp.plane.signedDistance(free_pts[j]);
            band += std::abs(d) <= p.skin_depth;
            behind += d < 0.0;
            inside += sp.box.contains(free_pts[j]);
          }
          if (double(band) >= p.grow_inside * size && double(inside) >= p.grow_inside * size &&
              double(behind) >= p.skin_behind * size)
            taking.push_back(&sp);
        }
        if (taking.empty()) return;
        for (const std::uint32_t j : piece) {
          const SkinPlane* best = nullptr;  // the nearest plane; ties: the lower uid
          double best_d = std::numeric_limits<double>::infinity();
          for (const SkinPlane* sp : taking)
            if (const double d = std::abs(sp->plane.signedDistance(free_pts[j])); d < best_d) {
              best = sp;
              best_d = d;
            }
          if (best_d > p.skin_depth) continue;
          instance[free_idx[j]] = best->uid;
          ++out.skin;
        }
      };
      for (const std::uint32_t r : roots) {
        const auto& piece = pieces[r];
        if (piece.size() > p.grow_max_points) continue;
        if (!growPiece(piece)) skinPiece(piece);
      }
    }
  }
  return out;
}

}  // namespace rescan::transfer
