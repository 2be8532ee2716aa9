// Registration of a later scan to the model's frame (see registration.h): gravity from the floor, yaw and
// floor translation from wall pairs, scored and refined with the proposals' kernels on static structure.
#include "engine/register/registration.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <unordered_map>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"
#include "engine/points/spacing.h"
#include "kernels/propose/device_field.h"

namespace rescan::registration {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kMaxScorePoints = 65535;  // the scoring kernel's limit per object

// Heading of a horizontal direction, in the sense of Pose::floor's yaw (+X towards -Z is positive), so
// that turning by yaw adds yaw to it.
double heading(const Vec3d& n) { return std::atan2(-n.z(), n.x()); }

double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

Vec3d horizontal(const Vec3d& n) {
  Vec3d h(n.x(), 0.0, n.z());
  const double l = h.norm();
  return l > 1e-9 ? Vec3d(h / l) : Vec3d::UnitX();
}

// `c` with normals (estimated when missing; the model's placed geometry carries its objects' normals).
PointCloud withNormals(PointCloud c) {
  if (!c.hasNormals() && !c.empty()) points::estimateNormals(c);
  return c;
}

// Positions and normals of the points where mask is 1 (all points without a mask).
PointCloud masked(const PointCloud& cloud, const std::vector<std::uint8_t>* mask) {
  PointCloud c;
  const auto n = mask ? static_cast<std::size_t>(std::count(mask->begin(), mask->end(), std::uint8_t{1})) : cloud.size();
  c.positions.reserve(n);
  c.normals.reserve(n);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (!mask || (*mask)[i]) {
      c.positions.push_back(cloud.positions[i]);
      c.normals.push_back(cloud.normals[i]);
    }
  return c;
}

// Positions and normals of `cloud`, Poisson-disk thinned to at most kMaxScorePoints: the scored object.
PointCloud scoredSample(const PointCloud& cloud, float radius, std::uint64_t seed) {
  const PointCloud c = masked(cloud, nullptr);
  if (c.empty()) return c;
  for (float r = radius;; r *= 1.5f) {
    PointCloud s = points::poissonDisk(c, {.radius = r, .seed = seed});
    if (s.size() <= kMaxScorePoints) {
      s.radius.clear();
      return s;
    }
  }
}

// A wall constraint on the floor translation t of one yaw: n . t = c (n horizontal, unit).
struct Constraint {
  Vec3d n;
  double c = 0.0;
};

struct Candidate {
  Pose pose;
  double score = 0.0;
};

// Candidate poses without near-duplicates: a pose is added unless one already kept lies within 2 cm and
// 0.5 degree of it. The kept poses are hashed by 2 cm cells of their translation, so a new pose is compared
// with those of the 27 cells around it only (the same answer as comparing with all: a duplicate is less
// than one cell away), not with every candidate (13 k of them in a cluttered room: that was 0.2 s).
class DistinctPoses {
 public:
  void add(const Pose& p) {
    const auto [cx, cy, cz] = cellOf(p);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(cx + dx, cy + dy, cz + dz));
          if (it == cells_.end()) continue;
          for (const std::size_t i : it->second)
            if (poses_[i].distanceTo(p) < kDistance && poses_[i].rotationAngleTo(p) < kAngle) return;
        }
    cells_[key(cx, cy, cz)].push_back(poses_.size());
    poses_.push_back(p);
  }
  const std::vector<Pose>& poses() const { return poses_; }

 private:
  static constexpr double kDistance = 0.02, kAngle = 0.5 * kDeg;
  static std::array<std::int64_t, 3> cellOf(const Pose& p) {
    return {static_cast<std::int64_t>(std::floor(p.t.x() / kDistance)), static_cast<std::int64_t>(std::floor(p.t.y() / kDistance)),
            static_cast<std::int64_t>(std::floor(p.t.z() / kDistance))};
  }
  static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    const auto f = [](std::int64_t v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFF; };
    return (f(x) << 42) | (f(y) << 21) | f(z);
  }
  std::vector<Pose> poses_;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

// The `keep` best of `poses` by `scores` (one per pose), best first; ties keep their order.
std::vector<Pose> bestScored(const std::vector<Pose>& poses, const std::vector<double>& scores, std::size_t keep) {
  std::vector<std::size_t> order(poses.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  order.resize(std::min(order.size(), keep));
  std::vector<Pose> out;
  for (const std::size_t i : order) out.push_back(poses[i]);
  return out;
}

// Floor and walls of a Poisson-disk subset: its points are sample_radius apart or more, so the finder's
// connected pieces are linked over 1.5 spacings at least (at its own 5 cm voxels a 5-10 cm subset would fall
// apart into single points, and no floor would be found).
arrange::StaticStructure findStructure(const PointCloud& cloud, const arrange::StaticParams& statics) {
  arrange::StaticParams p = statics;
  const double spacing = points::medianSpacing(cloud.positions, points::spacingStride(cloud.size()));
  p.component_cell = std::max(p.component_cell, static_cast<float>(1.5 * spacing));
  return arrange::detectStaticStructure(cloud, p);
}

}  // namespace

PointCloud placedGeometry(const TemporalModel& model, bool all) {
  // The objects in placement order, as concatenate() would join them (normals only when every object has
  // them), appended in place instead of copying the growing cloud once per object.
  PointCloud out;
  if (model.arrangements.empty()) return out;
  std::vector<const PointCloud*> geometry;
  std::vector<const Pose*> pose;
  std::size_t n = 0;
  bool normals = true;
  for (const Placement& pl : model.arrangements.back().placements) {
    const ObjectModel* o = model.find(pl.uid);
    if (!o || o->geometry.empty() || (!all && !model.isStatic(*o))) continue;
    geometry.push_back(&o->geometry);
    pose.push_back(&pl.pose);
    n += o->geometry.size();
    normals = normals && o->geometry.hasNormals();
  }
  out.positions.reserve(n);
  if (normals) out.normals.reserve(n);
  for (std::size_t k = 0; k < geometry.size(); ++k) {
    PointCloud g = transformed(*geometry[k], *pose[k]);
    out.positions.insert(out.positions.end(), g.positions.begin(), g.positions.end());
    if (normals) out.normals.insert(out.normals.end(), g.normals.begin(), g.normals.end());
  }
  return out;
}

Registration registerScan(const TemporalModel& model, const PointCloud& scan_in, gpu::Context* ctx,
                          const std::string& scan_name, const RegisterParams& params,
                          const arrange::StaticParams& statics_in) {
  const auto t0 = Clock::now();
  if (model.arrangements.empty()) throw InvalidArgument("registration::registerScan: the model has no arrangement");
  if (scan_in.empty()) throw InvalidArgument("registration::registerScan: the scan '" + scan_name + "' has no points");
  if (!(params.sample_radius > 0.f) || !(params.tie_margin >= 0.0) || params.refine < 1)
    throw InvalidArgument("registration::registerScan: sample_radius must be > 0, tie_margin >= 0, refine >= 1");
  auto refuse = [&](const std::string& why) {
    return IoError(scan_name + ": cannot register the scan to the model: " + why +
                   " (a scan already in the model's frame can skip registration: --no-register)");
  };
  Registration out;
  auto phase_start = t0;
  auto phase = [&phase_start] {  // seconds since the previous phase ended
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - phase_start).count();
    phase_start = now;
    return s;
  };
  arrange::StaticParams statics = statics_in;
  statics.oracle_from_labels = false;

  // The model's static structure, and its floor and walls.
  // Floors and walls are found on Poisson-disk subsets (sample_radius): their planes are least-squares fits
  // to thousands of points either way, and only the scored subset of the scan needs a static mask.
  const PointCloud model_static = withNormals(placedGeometry(model, false));
  if (model_static.empty()) throw refuse("the model has no static structure (floor, walls)");
  const arrange::StaticStructure ms = findStructure(scoredSample(model_static, params.sample_radius, statics.seed), statics);
  if (!ms.has_floor) throw refuse("no floor found in the model's static structure");
  out.model_walls = ms.walls.size();
  out.times.model_structure = phase();

  // Gravity: the scan's floor normal to +Y, its height to the model's.
  const PointCloud scan = scoredSample(withNormals(scan_in), params.sample_radius, statics.seed);
  const arrange::StaticStructure ss = findStructure(scan, statics);
  if (!ss.has_floor) throw refuse("no floor found in the scan");
  out.scan_walls = ss.walls.size();
  out.times.scan_structure = phase();
  if (ss.walls.empty() || ms.walls.empty())
    throw refuse("nothing fixes the yaw: " + std::to_string(ss.walls.size()) + " walls found in the scan, " +
                 std::to_string(ms.walls.size()) + " in the model");
  const Mat3d tilt = Eigen::Quaterniond::FromTwoVectors(ss.floor.normal, Vec3d::UnitY()).toRotationMatrix();
  out.tilt_deg = std::acos(std::clamp(ss.floor.normal.dot(Vec3d::UnitY()), -1.0, 1.0)) / kDeg;
  // Planes n . x + d = 0 with n up: the turned floor is y = -d.
  const double dy = -ms.floor.offset - (-ss.floor.offset);

  // Candidate yaws: a scan wall normal onto a model wall normal, either sign; 0 first.
  std::vector<double> yaws{0.0};
  auto addYaw = [&](double y) {
    y = wrapAngle(y);
    for (const double q : yaws)
      if (std::abs(wrapAngle(q - y)) < 0.5 * kDeg) return;
    yaws.push_back(y);
  };
  std::vector<Vec3d> scan_normals;  // walls, turned upright, horizontal
  for (const arrange::Plane& w : ss.walls) scan_normals.push_back(horizontal(tilt * w.normal));
  for (const Vec3d& sn : scan_normals)
    for (const arrange::Plane& mw : ms.walls) {
      const double base = heading(horizontal(mw.normal)) - heading(sn);
      addYaw(base);
      addYaw(base + std::numbers::pi);
    }

  // Per yaw, the floor translations that put parallel walls onto each other.
  const double cos_parallel = std::cos(params.wall_parallel_deg * kDeg);
  const double sin_apart = std::sin(params.min_constraint_angle_deg * kDeg);
  DistinctPoses distinct_poses;
  distinct_poses.add(Pose::identity());
  for (const double yaw : yaws) {
    const Pose turn = Pose::floor(0.0, 0.0, yaw);
    const Mat3d R = turn.R * tilt;
    std::vector<Constraint> cons;
    for (std::size_t i = 0; i < ss.walls.size(); ++i) {
      const Vec3d sn = turn.R * scan_normals[i];
      for (const arrange::Plane& mw : ms.walls) {
        const Vec3d mn = horizontal(mw.normal);
        const double dot = sn.dot(mn);
        if (std::abs(dot) < cos_parallel) continue;
        const double sign = dot < 0.0 ? -1.0 : 1.0;
        cons.push_back({mn, sign * ss.walls[i].offset - mw.offset});
      }
    }
    std::vector<Vec3d> ts{Vec3d::Zero()};
    for (const Constraint& c : cons) ts.push_back(c.c * c.n);
    for (std::size_t i = 0; i < cons.size(); ++i)
      for (std::size_t j = i + 1; j < cons.size(); ++j) {
        const double det = cons[i].n.x() * cons[j].n.z() - cons[i].n.z() * cons[j].n.x();
        if (std::abs(det) < sin_apart) continue;
        const double x = (cons[i].c * cons[j].n.z() - cons[j].c * cons[i].n.z()) / det;
        const double z = (cons[i].n.x() * cons[j].c - cons[j].n.x() * cons[i].c) / det;
        ts.emplace_back(x, 0.0, z);
      }
    for (const Vec3d& t : ts) {
      if (Eigen::Vector2d(t.x(), t.z()).norm() > params.max_translation) continue;
      distinct_poses.add(Pose{R, Vec3d(t.x(), dy, t.z())});
    }
  }
  const std::vector<Pose>& poses = distinct_poses.poses();
  out.candidates = poses.size();

  // Score every candidate on a coarse sample of the scan's structure, refine the best on a finer one.
  const NearestField static_field = vdb::buildNearestField(model_static, params.field);
  const kernels::DeviceField sfield(ctx, static_field);
  out.times.static_field = phase();
  // The scan's static points: `scan` is a Poisson-disk subset at sample_radius or wider already, so thinning
  // its static points at sample_radius again would keep every one of them.
  const PointCloud fine = masked(scan, &ss.is_static);
  const PointCloud coarse = scoredSample(fine, 2.0f * params.sample_radius, statics.seed);
  if (fine.empty()) throw refuse("no static structure found in the scan");
  // Many candidates (13 k in a cluttered room): the best `prefilter` of a pass on a sample twice as coarse
  // go on to the coarse sample.
  std::vector<Pose> best = poses;
  if (params.prefilter > 0 && best.size() > params.prefilter) {
    const PointCloud coarser = scoredSample(fine, 4.0f * params.sample_radius, statics.seed);
    best = bestScored(best, kernels::scorePoses(sfield, coarser, best, params.score), params.prefilter);
  }
  best = bestScored(best, kernels::scorePoses(sfield, coarse, best, params.score), params.refine);
  out.times.score = phase();
  const kernels::IcpRefineResult refined = kernels::refinePoses(sfield, fine, best, params.icp);
  const std::vector<double> fine_scores = kernels::scorePoses(sfield, fine, refined.poses, params.score);
  out.times.refine = phase();

  std::size_t pick = 0;
  for (std::size_t i = 1; i < fine_scores.size(); ++i)
    if (fine_scores[i] > fine_scores[pick]) pick = i;
  const double top = fine_scores[pick];
  if (top < params.min_score)
    throw refuse("no pose explains the scan's static structure (best " + std::to_string(top) + " of " +
                 std::to_string(poses.size()) + " candidates, at least " + std::to_string(params.min_score) +
                 " needed; " + std::to_string(ss.walls.size()) + " walls in the scan, " +
                 std::to_string(ms.walls.size()) + " in the model)");
  // Near ties (a symmetric room): every scan point against the whole model. Refined candidates often
  // converge on one pose (an aligned scan: the identity and its neighbours, 0.1 mm apart); when every tied
  // pose lies within the registration's noise of the best (apply_translation, apply_rotation_deg) there is
  // nothing to tell apart, and the whole model's field (the costliest part, bench/bench_register.cpp) is
  // not built.
  std::vector<Pose> tied;
  std::vector<std::size_t> tied_index;
  bool distinct = false;
  const Pose& q = refined.poses[pick];
  for (std::size_t i = 0; i < fine_scores.size(); ++i)
    if (fine_scores[i] >= top - params.tie_margin) {
      tied.push_back(refined.poses[i]);
      tied_index.push_back(i);
      distinct = distinct || refined.poses[i].distanceTo(q) >= params.apply_translation ||
                 refined.poses[i].rotationAngleTo(q) >= params.apply_rotation_deg * kDeg;
    }
  if (distinct) {
    const PointCloud model_all = withNormals(placedGeometry(model, true));
    const NearestField all_field = vdb::buildNearestField(model_all, params.field);
    const kernels::DeviceField afield(ctx, all_field);
    const std::vector<double> full = kernels::scorePoses(afield, scan, tied, params.score);
    std::size_t b = 0;
    for (std::size_t i = 1; i < full.size(); ++i)
      if (full[i] > full[b]) b = i;
    pick = tied_index[b];
    out.full_score = full[b];
    out.times.tie_break = phase();
  }
  out.static_score = fine_scores[pick];
  out.found = refined.poses[pick];
  out.yaw_deg = out.found.yaw() / kDeg;
  out.translation = out.found.t;
  out.applied = out.found.t.norm() >= params.apply_translation ||
                Pose::identity().rotationAngleTo(out.found) >= params.apply_rotation_deg * kDeg;
  out.pose = out.applied ? out.found : Pose::identity();
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  log::debug(scan_name, ": registration: yaw ", out.yaw_deg, " deg, tilt ", out.tilt_deg, " deg, translation (",
             out.translation.x(), ", ", out.translation.y(), ", ", out.translation.z(), ") m, static score ",
             out.static_score, ", ", out.candidates, " candidates, ", out.applied ? "applied" : "within noise, not applied",
             " (", out.seconds, " s: model structure ", out.times.model_structure, ", scan structure ",
             out.times.scan_structure, ", static field ", out.times.static_field, ", score ", out.times.score,
             ", refine ", out.times.refine, ", tie-break ", out.times.tie_break, ")");
  return out;
}

}  // namespace rescan::registration
