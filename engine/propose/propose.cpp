// Pose proposal (Rescan section 3.3; docs/propose.md "Pipeline"); see propose.h. Differences from the
// authors' code (docs/propose.md "Differences from the reference and why"):
// rejected poses are really dropped (not marked -1 and kept), ICP never centres source and target on
// their own centroids (engine/core/icp_system.h), every reduction is order-fixed.
#include "engine/propose/propose.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <string>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"
#include "kernels/propose/device_field.h"

namespace rescan::propose {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void checkParams(const ProposeParams& p) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("proposePoses: " + what); };
  if (!(p.grid_step > 0.0f) || !std::isfinite(p.grid_step)) bad("grid_step must be positive");
  if (p.grid_margin < 0 || p.grid_margin > 1000) bad("grid_margin must be in 0..1000");
  if (p.yaw_steps < 1 || p.yaw_steps > 3600) bad("yaw_steps must be in 1..3600");
  if (!(p.nms_voxel > 0.0f)) bad("nms_voxel must be positive");
  if (!(p.nms_distance >= 0.0) || !(p.nms_overlap >= 0.0)) bad("NMS distance and overlap must be >= 0");
  if (p.max_candidates == 0) bad("max_candidates must be >= 1");
  if (p.everywhere_iterations < 0) bad("everywhere_iterations must be >= 0");
  if (!std::isfinite(p.keep_floor)) bad("keep_floor must be finite");
}

Vec3d centroidOf(const PointCloud& c) {
  Vec3d s = Vec3d::Zero();
  for (const Vec3f& p : c.positions) s += p.cast<double>();
  return c.empty() ? s : Vec3d(s / static_cast<double>(c.size()));
}

// Sorted voxel keys of the posed cloud.
std::vector<std::uint64_t> voxelKeys(const PointCloud& c, const Pose& pose, float voxel) {
  std::vector<std::uint64_t> keys;
  keys.reserve(c.size());
  const double inv = 1.0 / voxel;
  for (const Vec3f& p : c.positions) {
    const Vec3d q = pose.R * p.cast<double>() + pose.t;
    const auto k = [&](double v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv)) + (1 << 20)) & 0x1FFFFF; };
    keys.push_back(k(q.x()) | (k(q.y()) << 21) | (k(q.z()) << 42));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

double overlapOf(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  if (a.empty() || b.empty()) return 0.0;
  std::size_t i = 0, j = 0, common = 0;
  while (i < a.size() && j < b.size()) {
    if (a[i] < b[j]) ++i;
    else if (b[j] < a[i]) ++j;
    else { ++common; ++i; ++j; }
  }
  return static_cast<double>(common) / static_cast<double>(std::min(a.size(), b.size()));
}

constexpr std::size_t kMaxScorePoints = 65535;  // kernels/propose/score_poses.h limit

bool byScore(const PoseCandidate& a, const PoseCandidate& b) { return a.score > b.score; }

// Keeps the indices i with score[i] > threshold, in order.
// Keeps the poses scoring above `threshold`, and also the best `keep_best` scoring above `floor` (ties at
// the last place kept too, so the result does not depend on the order).
void rejectBelow(std::vector<Pose>& poses, std::vector<double>& scores, double threshold, std::size_t keep_best,
                 double floor) {
  double kth = threshold;
  if (keep_best > 0 && !scores.empty()) {
    std::vector<double> s = scores;
    const std::size_t k = std::min(keep_best, s.size()) - 1;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(k), s.end(), std::greater<>());
    kth = s[k];
  }
  std::size_t w = 0;
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (scores[i] > threshold || (scores[i] >= kth && scores[i] > floor)) {
      poses[w] = poses[i];
      scores[w] = scores[i];
      ++w;
    }
  poses.resize(w);
  scores.resize(w);
}

// The cloud with at most `max` points (the finest level that fits the kernel's limit).
const PointCloud& levelAtMost(const points::PointLevels& lv, int want, std::size_t max) {
  for (int i = want; i < 4; ++i)
    if (lv.level[i].size() <= max) return lv.level[i];
  return lv.level[3];
}

}  // namespace

std::vector<PoseCandidate> suppressNonMaxima(const std::vector<PoseCandidate>& sorted, const PointCloud& object,
                                             double distance, double overlap, float voxel, std::size_t max_keep) {
  std::vector<PoseCandidate> kept;
  std::vector<Vec3d> kept_c;
  std::vector<std::vector<std::uint64_t>> kept_v;
  const Vec3d c = centroidOf(object);
  double radius = 0.0;
  for (const Vec3f& p : object.positions) radius = std::max(radius, (p.cast<double>() - c).norm());
  for (const PoseCandidate& cand : sorted) {
    if (kept.size() >= max_keep && !cand.from_history) continue;
    const Vec3d pc = cand.pose.R * c + cand.pose.t;
    bool drop = false;
    std::vector<std::uint64_t> vox;
    bool have_vox = false;
    for (std::size_t k = 0; k < kept.size() && !drop && !cand.from_history; ++k) {
      const double d = (pc - kept_c[k]).norm();
      if (d < distance) {
        drop = true;
        break;
      }
      if (overlap < 1.0 && d < 2.0 * radius + voxel) {
        if (!have_vox) {
          vox = voxelKeys(object, cand.pose, voxel);
          have_vox = true;
        }
        if (kept_v[k].empty()) kept_v[k] = voxelKeys(object, kept[k].pose, voxel);
        if (overlapOf(vox, kept_v[k]) > overlap) drop = true;
      }
    }
    if (drop) continue;
    kept.push_back(cand);
    kept_c.push_back(pc);
    kept_v.push_back(have_vox ? std::move(vox) : std::vector<std::uint64_t>{});
  }
  return kept;
}

namespace {

// The object's past poses (every arrangement's placement of `uid`, duplicates once) and y, the height of
// its latest placement (0 without one).
struct History {
  double y = 0.0;
  std::vector<Pose> poses;
};

History historyOf(const TemporalModel& model, std::int32_t uid) {
  History h;
  for (const Arrangement& a : model.arrangements)
    if (const Placement* pl = a.find(uid)) {
      h.y = pl->pose.t.y();
      bool dup = false;
      for (const Pose& q : h.poses) dup = dup || q.isApprox(pl->pose, 1e-9);
      if (!dup) h.poses.push_back(pl->pose);
    }
  return h;
}

// Grid over the scan bounds (+ margin), x-z, yaw, at height y: yaw outermost, then x, then z.
std::vector<Pose> gridPoses(const Aabb& box, double y, const ProposeParams& params) {
  const double step = params.grid_step;
  const auto cells = [&](float lo, float hi) {
    return static_cast<std::int64_t>(std::floor((static_cast<double>(hi) - lo) / step)) + 1 + 2 * params.grid_margin;
  };
  const std::int64_t nx = cells(box.min.x(), box.max.x()), nz = cells(box.min.z(), box.max.z());
  if (nx * nz * params.yaw_steps > 50'000'000)
    throw InvalidArgument("proposePoses: the grid would have " + std::to_string(nx * nz * params.yaw_steps) + " poses");
  std::vector<Pose> poses;
  poses.reserve(static_cast<std::size_t>(nx * nz * params.yaw_steps));
  for (int k = 0; k < params.yaw_steps; ++k) {
    const double yaw = 2.0 * std::numbers::pi * k / params.yaw_steps;
    for (std::int64_t i = 0; i < nx; ++i)
      for (std::int64_t j = 0; j < nz; ++j)
        poses.push_back(Pose::floor(box.min.x() + static_cast<double>(i - params.grid_margin) * step,
                                    box.min.z() + static_cast<double>(j - params.grid_margin) * step, yaw, y));
  }
  return poses;
}

// The object's clouds at its four Poisson levels (the finer three at most the scoring kernel's point limit)
// and, for a large enough object, a 16 cm Poisson-disk subset of the 8 cm level.
struct ObjectLevels {
  const PointCloud& l16;  // empty: no 16 cm level
  const PointCloud& l8;
  const PointCloud& l4;
  const PointCloud& l2;
  const PointCloud& l1;
};

// Scores `poses` on the 16 (when present), 8, 4 and 2 cm levels in turn, dropping those at or below each
// level's threshold. Returns the scores of the survivors (at 2 cm); counts the work in `res`, the stages
// in `ost`.
std::vector<double> scoreCoarseToFine(const kernels::DeviceField& dfield, const ObjectLevels& lv, const ProposeParams& params,
                                      std::vector<Pose>& poses, ProposeResult& res, ObjectStats& ost) {
  std::vector<double> scores;
  const struct { const char* name; const PointCloud* cloud; float keep; } levels[4] = {
      {"score_16cm", &lv.l16, params.keep_16cm}, {"score_8cm", &lv.l8, params.keep_8cm},
      {"score_4cm", &lv.l4, params.keep_4cm}, {"score_2cm", &lv.l2, params.keep_2cm}};
  for (const auto& L : levels) {
    if (L.cloud->empty()) continue;
    const auto t = Clock::now();
    const std::size_t in = poses.size();
    scores = kernels::scorePoses(dfield, *L.cloud, poses, params.score);
    res.poses_scored += poses.size();
    res.point_pose_evaluations += poses.size() * L.cloud->size();
    rejectBelow(poses, scores, L.keep, params.keep_best, params.keep_floor);
    ost.stages.push_back({L.name, in, poses.size(), L.cloud->size(), since(t)});
  }
  return scores;
}

// Candidates from `poses` and their `scores`, best first (stable: input order breaks ties), NMS'd down to
// at most `max_keep` (from_history candidates always kept).
std::vector<PoseCandidate> bestCandidates(const std::vector<Pose>& poses, const std::vector<double>& scores,
                                          const std::vector<bool>& from_history, const PointCloud& l8,
                                          const ProposeParams& params, std::size_t max_keep) {
  std::vector<PoseCandidate> cands(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) cands[i] = {poses[i], scores[i], from_history[i]};
  std::stable_sort(cands.begin(), cands.end(), byScore);
  return suppressNonMaxima(cands, l8, params.nms_distance, params.nms_overlap, params.nms_voxel, max_keep);
}

// The candidates of one object with geometry: grid, optional ICP everywhere, coarse-to-fine scoring, NMS,
// ICP of the survivors, past poses added, 1 cm re-score, final NMS.
std::vector<PoseCandidate> proposeObject(const TemporalModel& model, const ObjectModel& obj, const kernels::DeviceField& dfield,
                                         const Aabb& box, const ProposeParams& params, ProposeResult& res, ObjectStats& ost) {
  PointCloud geom;
  geom.positions = obj.geometry.positions;
  geom.normals = obj.geometry.normals;
  if (!geom.hasNormals()) points::estimateNormals(geom);
  const points::PointLevels pl = points::buildLevels(geom, hashIndex(params.seed, static_cast<std::uint64_t>(obj.uid)));
  PointCloud l16;
  if (params.coarse_min_points > 0 && pl.level[3].size() >= params.coarse_min_points)
    l16 = points::poissonDisk(pl.level[3], {.radius = 0.16f, .seed = hashIndex(hashIndex(params.seed, static_cast<std::uint64_t>(obj.uid)), 4)});
  const ObjectLevels lv{l16, pl.level[3], levelAtMost(pl, 2, kMaxScorePoints), levelAtMost(pl, 1, kMaxScorePoints),
                        levelAtMost(pl, 0, kMaxScorePoints)};
  const History history = historyOf(model, obj.uid);

  auto t = Clock::now();
  std::vector<Pose> poses = gridPoses(box, history.y, params);
  ost.stages.push_back({"grid", 0, poses.size(), 0, since(t)});

  if (params.icp_everywhere && params.everywhere_iterations > 0) {
    t = Clock::now();
    kernels::IcpRefineParams ip = params.icp;
    ip.iterations = params.everywhere_iterations;
    const kernels::IcpRefineResult r = kernels::refinePoses(dfield, lv.l8, poses, ip);
    poses = r.poses;
    res.point_pose_evaluations += r.point_evaluations;
    ost.stages.push_back({"icp_everywhere", poses.size(), poses.size(), lv.l8.size(), since(t)});
  }

  const std::vector<double> scores = scoreCoarseToFine(dfield, lv, params, poses, res, ost);

  t = Clock::now();
  const std::vector<PoseCandidate> cands =
      bestCandidates(poses, scores, std::vector<bool>(poses.size(), false), lv.l8, params, params.max_refine);
  ost.stages.push_back({"nms", poses.size(), cands.size(), lv.l8.size(), since(t)});

  // ICP refinement of the survivors (history poses are kept as they were: an unmoved object's pose
  // must survive exactly).
  t = Clock::now();
  std::vector<Pose> refine(cands.size());
  for (std::size_t i = 0; i < cands.size(); ++i) refine[i] = cands[i].pose;
  const kernels::IcpRefineResult rr = kernels::refinePoses(dfield, lv.l2, refine, params.icp);
  res.point_pose_evaluations += rr.point_evaluations;
  ost.stages.push_back({"icp", refine.size(), refine.size(), lv.l2.size(), since(t)});

  // History, then the 1 cm re-score of everything.
  std::vector<Pose> all = rr.poses;
  std::vector<bool> hist(all.size(), false);
  for (const Pose& h : history.poses) {
    all.push_back(h);
    hist.push_back(true);
  }
  ost.stages.push_back({"history", rr.poses.size(), all.size(), 0, 0.0});
  t = Clock::now();
  const std::vector<double> fine = kernels::scorePoses(dfield, lv.l1, all, params.score);
  res.poses_scored += all.size();
  res.point_pose_evaluations += all.size() * lv.l1.size();
  ost.stages.push_back({"rescore_1cm", all.size(), all.size(), lv.l1.size(), since(t)});

  t = Clock::now();
  const std::size_t room = params.max_candidates > history.poses.size() ? params.max_candidates - history.poses.size() : 0;
  std::vector<PoseCandidate> fc = bestCandidates(all, fine, hist, lv.l8, params, room);
  ost.stages.push_back({"final", all.size(), fc.size(), 0, since(t)});
  return fc;
}

}  // namespace

ProposeResult proposePoses(const TemporalModel& model, const PointCloud& scan_in, gpu::Context* ctx,
                           const ProposeParams& params) {
  const auto t_all = Clock::now();
  checkParams(params);
  model.validate();
  scan_in.validate("proposePoses: scan");
  if (scan_in.empty()) throw InvalidArgument("proposePoses: the scan is empty");
  if (firstNonFinite(scan_in) >= 0)
    throw InvalidArgument("proposePoses: non-finite scan coordinate at point " + std::to_string(firstNonFinite(scan_in)));
  ProposeResult res;
  res.device = kernels::deviceName(ctx);

  // The scan's lookup structure, once.
  const auto t = Clock::now();
  PointCloud scan_normals;
  const PointCloud* scan = &scan_in;
  if (!scan_in.hasNormals()) {
    scan_normals.positions = scan_in.positions;
    points::estimateNormals(scan_normals);
    scan = &scan_normals;
  }
  auto field = std::make_shared<const NearestField>(vdb::buildNearestField(*scan, params.field));
  res.field = field;
  const kernels::DeviceField dfield(ctx, *field);
  res.field_seconds = since(t);
  const Aabb box = bounds(*scan);

  // One task per dynamic object; each writes only its own slots, and the counters are summed in object
  // order after, so the result does not depend on the schedule. The Vulkan kernels share the
  // DeviceField's scratch buffers, so with a device the objects go one at a time (each dispatch already
  // fills the device).
  std::vector<const ObjectModel*> dynamic;
  for (const ObjectModel& obj : model.objects)
    if (!model.isStatic(obj)) dynamic.push_back(&obj);
  std::vector<ObjectProposals> props(dynamic.size());
  std::vector<ObjectStats> stats(dynamic.size());
  std::vector<ProposeResult> counts(dynamic.size());
  const auto one = [&](std::size_t i) {
    const ObjectModel& obj = *dynamic[i];
    const auto t_obj = Clock::now();
    props[i].uid = stats[i].uid = obj.uid;
    props[i].class_id = stats[i].class_id = obj.class_id;
    if (obj.geometry.empty()) return;
    props[i].candidates = proposeObject(model, obj, dfield, box, params, counts[i], stats[i]);
    stats[i].seconds = since(t_obj);
  };
  if (dfield.context())
    for (std::size_t i = 0; i < dynamic.size(); ++i) one(i);
  else
    tbb::parallel_for(std::size_t{0}, dynamic.size(), one);
  for (std::size_t i = 0; i < dynamic.size(); ++i) {
    res.poses_scored += counts[i].poses_scored;
    res.point_pose_evaluations += counts[i].point_pose_evaluations;
    if (!dynamic[i]->geometry.empty())
      log::debug("proposePoses: object ", props[i].uid, ": ", props[i].candidates.size(), " candidates, best ",
                 props[i].candidates.empty() ? 0.0 : props[i].candidates.front().score, " (", stats[i].seconds, " s)");
    res.proposals.objects.push_back(std::move(props[i]));
    res.objects.push_back(std::move(stats[i]));
  }
  res.seconds = since(t_all);
  return res;
}

}  // namespace rescan::propose
