// Re-identification of lost objects; see reidentify.h.
#include "engine/transfer/reidentify.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/grid_index.h"

namespace rescan::transfer {
namespace {

// Height of the object's latest placement (0 without one).
double latestHeight(const TemporalModel& model, std::int32_t uid) {
  for (auto a = model.arrangements.rbegin(); a != model.arrangements.rend(); ++a)
    if (const Placement* p = a->find(uid)) return p->pose.t.y();
  return 0.0;
}

// Scan points explained by the model (object frame, indexed) at `pose`: their number, or with `soft` the
// sum of 1 - (d / dist)^2 over them (which still rises as a pose closes in on the best one).
double explainedAt(const points::GridIndex& index, std::span<const Vec3f> pts, const Pose& pose, float dist, bool soft = false) {
  const Eigen::Matrix3d Rt = pose.R.transpose();
  double n = 0.0;
  points::Neighbor nb;
  const double inv2 = 1.0 / (double(dist) * dist);
  for (const Vec3f& q : pts) {
    const Vec3f g = (Rt * (q.cast<double>() - pose.t)).cast<float>();
    if (!soft) n += index.anyWithin(g, dist);
    else if (index.nearest(g, dist, nb)) n += 1.0 - double(nb.dist2) * inv2;
  }
  return n;
}

// The piece's points explained at `pose` (`index` over the model's positions, `colours` the model's), with
// the mean colour of those points and of the model points nearest them ([0, 1]; zero without colours).
struct Explained {
  std::size_t n = 0;
  Eigen::Vector3d piece_colour = Eigen::Vector3d::Zero(), model_colour = Eigen::Vector3d::Zero();
};
Explained explainedWithColour(const points::GridIndex& index, const PointCloud& piece, std::span<const Rgb> colours,
                              const Pose& pose, float dist) {
  const Eigen::Matrix3d Rt = pose.R.transpose();
  const bool coloured = piece.hasColors() && !colours.empty();
  Explained e;
  points::Neighbor nb;
  for (std::size_t i = 0; i < piece.size(); ++i) {
    const Vec3d g = Rt * (piece.positions[i].cast<double>() - pose.t);
    if (!index.nearest(g.cast<float>(), dist, nb)) continue;
    ++e.n;
    if (!coloured) continue;
    const Rgb &a = piece.colors[i], &b = colours[nb.index];
    e.piece_colour += Eigen::Vector3d(a[0], a[1], a[2]);
    e.model_colour += Eigen::Vector3d(b[0], b[1], b[2]);
  }
  if (e.n > 0) {
    e.piece_colour /= 255.0 * double(e.n);
    e.model_colour /= 255.0 * double(e.n);
  }
  return e;
}

// The share of the piece's points (scan frame) whose place on the floor lies within the footprint of the
// model's bounding box `box` (object frame) at `pose`, grown by `slack` metres on every side.
double inFootprint(const PointCloud& piece, const Aabb& box, const Pose& pose, float slack) {
  const Eigen::Matrix3d Rt = pose.R.transpose();
  std::size_t in = 0;
  for (const Vec3f& q : piece.positions) {
    const Vec3d g = Rt * (q.cast<double>() - pose.t);
    in += g.x() >= box.min.x() - slack && g.x() <= box.max.x() + slack && g.z() >= box.min.z() - slack && g.z() <= box.max.z() + slack;
  }
  return piece.empty() ? 0.0 : double(in) / double(piece.size());
}

struct Scored {
  Pose pose;
  double hits = 0.0;
};

}  // namespace

PieceFit explainsAt(const ObjectModel& object, const PointCloud& piece, const Pose& pose, const ReidentifyParams& p) {
  if (!(p.match_distance > 0.f)) throw InvalidArgument("explainsAt: match_distance must be > 0");
  PieceFit fit;
  if (piece.empty() || object.geometry.empty()) return fit;
  const auto index = points::GridIndex::forNearest(object.geometry.positions, p.match_distance);
  const Explained e = explainedWithColour(index, piece, object.geometry.colors, pose, p.match_distance);
  fit.explained = double(e.n) / double(piece.size());
  if (e.n > 0 && piece.hasColors() && !object.geometry.colors.empty()) fit.colour_off = (e.piece_colour - e.model_colour).norm();
  return fit;
}

std::optional<Eigen::Vector3d> meanColour(const PointCloud& c) {
  if (!c.hasColors() || c.colors.empty()) return std::nullopt;
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const Rgb& q : c.colors) s += Eigen::Vector3d(q[0], q[1], q[2]);
  return s / (255.0 * double(c.colors.size()));
}

Vec3f yawInvariantExtents(std::span<const Vec3f> pts) {
  if (pts.empty()) return Vec3f::Zero();
  const Eigen::Vector2d centre = floorCentroid(pts);
  const double cx = centre.x(), cz = centre.y();
  double sxx = 0, szz = 0, sxz = 0;
  for (const auto& q : pts) {
    const double dx = q.x() - cx, dz = q.z() - cz;
    sxx += dx * dx;
    szz += dz * dz;
    sxz += dx * dz;
  }
  const double angle = 0.5 * std::atan2(2.0 * sxz, sxx - szz);
  const double c = std::cos(angle), s = std::sin(angle);
  double lo_u = 1e300, hi_u = -1e300, lo_v = 1e300, hi_v = -1e300, lo_y = 1e300, hi_y = -1e300;
  for (const auto& q : pts) {
    const double dx = q.x() - cx, dz = q.z() - cz;
    const double u = c * dx + s * dz, v = -s * dx + c * dz;
    lo_u = std::min(lo_u, u);
    hi_u = std::max(hi_u, u);
    lo_v = std::min(lo_v, v);
    hi_v = std::max(hi_v, v);
    lo_y = std::min(lo_y, double(q.y()));
    hi_y = std::max(hi_y, double(q.y()));
  }
  const float a = float(hi_u - lo_u), b = float(hi_v - lo_v);
  return Vec3f(std::max(a, b), std::min(a, b), float(hi_y - lo_y));
}

std::optional<Reidentified> reidentifyPiece(const TemporalModel& model, std::span<const std::int32_t> candidates,
                                            const PointCloud& piece, const ReidentifyParams& p,
                                            const std::function<bool(std::int32_t)>& admit) {
  if (!(p.match_distance > 0.f) || !(p.grid_step > 0.f) || p.yaw_steps < 1 || p.search_points == 0 ||
      !(p.min_explained >= 0.0 && p.min_explained <= 1.0) || !(p.min_explained_whole >= 0.0 && p.min_explained_whole <= 1.0) ||
      !(p.min_on_piece >= 0.0) || !(p.extent_slack >= 0.f) || !(p.max_colour_difference >= 0.0) ||
      !(p.prefilter_colour_difference >= 0.0))
    throw InvalidArgument("reidentifyPiece: match_distance and grid_step must be > 0, yaw_steps and search_points >= 1, "
                          "min_explained and min_explained_whole in [0, 1], min_on_piece, extent_slack and the colour differences >= 0");
  if (!p.enabled || piece.empty()) return std::nullopt;
  const Vec3f piece_ext = yawInvariantExtents(piece.positions);
  const std::optional<Eigen::Vector3d> piece_colour = meanColour(piece);
  Vec3d centre = Vec3d::Zero();
  for (const Vec3f& q : piece.positions) centre += q.cast<double>();
  centre /= double(piece.size());
  std::vector<Vec3f> sample;
  const std::size_t stride = std::max<std::size_t>(1, piece.size() / p.search_points);
  for (std::size_t i = 0; i < piece.size(); i += stride) sample.push_back(piece.positions[i]);

  std::optional<Reidentified> best;
  std::optional<points::GridIndex> piece_index;  // built on first use
  for (const std::int32_t uid : candidates) {
    const ObjectModel* o = model.find(uid);
    if (!o) throw InvalidArgument("reidentifyPiece: unknown uid " + std::to_string(uid));
    if (model.isStatic(*o) || o->geometry.empty()) continue;
    const Vec3f ext = yawInvariantExtents(o->geometry.positions);
    // A view is a part of the object: no wider than the model's footprint diagonal, no taller than it.
    if (piece_ext.x() > std::hypot(ext.x(), ext.y()) + p.extent_slack || piece_ext.z() > ext.z() + p.extent_slack) continue;
    const std::optional<Eigen::Vector3d> model_colour = meanColour(o->geometry);
    const bool coloured = model_colour && piece_colour;
    if (coloured && (*model_colour - *piece_colour).norm() > p.prefilter_colour_difference) {
      log::debug("reidentifyPiece: uid ", uid, " not on a piece of ", piece.size(), " points: another colour (",
                 (*model_colour - *piece_colour).norm(), " off overall)");
      continue;
    }
    if (admit && !admit(uid)) continue;
    const Aabb box = bounds(o->geometry);
    const double y = latestHeight(model, uid);
    // Coarse: the piece's centre at every grid point of the model's footprint, at every yaw.
    const auto coarse = points::GridIndex::forNearest(o->geometry.positions, p.grid_step);
    std::vector<Scored> scored;
    for (int k = 0; k < p.yaw_steps; ++k) {
      const double yaw = 2.0 * std::numbers::pi * k / p.yaw_steps;
      const Pose rot = Pose::floor(0.0, 0.0, yaw);
      for (double gx = box.min.x(); gx <= box.max.x() + 1e-9; gx += p.grid_step)
        for (double gz = box.min.z(); gz <= box.max.z() + 1e-9; gz += p.grid_step) {
          const Vec3d off = rot.R * Vec3d(gx, 0.0, gz);
          const Pose pose = Pose::floor(centre.x() - off.x(), centre.z() - off.z(), yaw, y);
          scored.push_back({pose, explainedAt(coarse, sample, pose, p.grid_step)});
        }
    }
    std::stable_sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) { return a.hits > b.hits; });
    double best_explained = 0.0, best_colour = 0.0;
    // Local refinement of the best few: a finer grid of shifts and turns, then the score on every point.
    const auto fine = points::GridIndex::forNearest(o->geometry.positions, p.match_distance);
    const double dyaw = 2.0 * std::numbers::pi / p.yaw_steps;
    for (std::size_t r = 0; r < std::min(p.refine_poses, scored.size()); ++r) {
      Pose at = scored[r].pose;
      double step = p.grid_step / 2.0, turn = dyaw / 2.0;
      double hits = explainedAt(fine, sample, at, p.match_distance, true);
      for (int round = 0; round < 5; ++round, step /= 2.0, turn /= 2.0) {
        const double yaw0 = std::atan2(at.R(0, 2), at.R(0, 0));
        Pose round_best = at;
        for (int dk = -2; dk <= 2; ++dk)
          for (int dx = -2; dx <= 2; ++dx)
            for (int dz = -2; dz <= 2; ++dz) {
              // Turn about the piece's centre so that a turn does not also shift the explained part away.
              const double yaw = yaw0 + dk * turn / 2.0;
              const Pose turned = Pose::floor(0.0, 0.0, yaw - yaw0);
              const Vec3d c = at.t - Vec3d(centre.x(), at.t.y(), centre.z());
              const Vec3d t = turned.R * c;
              const Pose cand = Pose::floor(centre.x() + t.x() + dx * step / 2.0, centre.z() + t.z() + dz * step / 2.0, yaw, y);
              const double h = explainedAt(fine, sample, cand, p.match_distance, true);
              if (h > hits) {
                hits = h;
                round_best = cand;
              }
            }
        at = round_best;
      }
      const Explained e = explainedWithColour(fine, piece, o->geometry.colors, at, p.match_distance);
      const double explained = double(e.n) / double(piece.size());
      const double colour_off = (e.piece_colour - e.model_colour).norm();
      if (explained > best_explained) best_explained = explained, best_colour = colour_off;
      if (coloured && colour_off > p.max_colour_difference) continue;
      if (best && explained <= best->explained) continue;
      // Below min_explained: a model that saw fewer sides than the piece shows explains less of it, but lies
      // on it whole, and the rest of the piece stands within its footprint (not beside it: another object in
      // the same piece).
      if (explained < p.min_explained) {
        if (explained < p.min_explained_whole || inFootprint(piece, box, at, p.extent_slack) < p.min_explained) continue;
        if (!piece_index) piece_index.emplace(points::GridIndex::forNearest(piece.positions, p.match_distance));
        if (points::shareNear(*piece_index, o->geometry.positions, at, p.match_distance) < p.min_on_piece) continue;
      }
      best = Reidentified{uid, at, explained};
    }
    log::debug("reidentifyPiece: uid ", uid, " on a piece of ", piece.size(), " points: explains ", best_explained,
               " of it, colour ", best_colour, " off there");
  }
  return best;
}

}  // namespace rescan::transfer
