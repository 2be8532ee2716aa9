// Geometry fusion (Rescan section 3.6). ICP works in the object frame: the segment is mapped by pose^-1
// and the model (target) stays fixed, so the model never moves and cannot drift; the correction is bounded
// per step (solveIcpStep's limits) and in total (max_correction_*), and refused beyond, never applied
// half-way. The reference's ICP centred source and target on their own centroids and its solve was
// unchecked (docs/reference.md, "ICP"); ours uses one pivot and the guarded shared step.
#include "engine/transfer/fusion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"

namespace rescan::transfer {
namespace {

// Positions, normals and colours (the model keeps the scan's colours, vdb::fitSurface carries them).
PointCloud orientedCopy(const PointCloud& in) {
  PointCloud c;
  c.positions = in.positions;
  c.normals = in.normals;
  c.colors = in.colors;
  return c;
}

// Normals for a cloud without them: PCA, oriented away from the vertical axis through the cloud's
// x-z centroid (outward for an object in its own frame).
void ensureNormals(PointCloud& c) {
  if (c.hasNormals() || c.empty()) return;
  points::NormalParams np;
  np.max_radius = 0.05f;
  points::estimateNormals(c, np);
  const Eigen::Vector2d centre = floorCentroid(c.positions);
  const double cx = centre.x(), cz = centre.y();
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3f out(c.positions[i].x() - float(cx), 0.f, c.positions[i].z() - float(cz));
    if (std::abs(c.normals[i].y()) < 0.8f && c.normals[i].dot(out) < 0.f) c.normals[i] = -c.normals[i];
  }
}

struct IcpOutcome {
  Pose correction;
  bool ok = false;
  std::string reason;
  int steps = 0;
  double rms = 0.0;
  double inliers = 0.0;
};

// Accumulates the ICP system for `src` posed by `acc` against the target; fixed chunks merged in order.
IcpSystem accumulate(const std::vector<Vec3f>& src, const std::vector<Vec3f>& src_n, const Pose& acc, const PointCloud& tgt,
                     const points::GridIndex& index, const Vec3d& pivot, const FusionParams& p, std::size_t& matches) {
  constexpr std::size_t kChunk = 1024;
  const std::size_t chunks = (src.size() + kChunk - 1) / kChunk;
  std::vector<IcpSystem> part(chunks);
  std::vector<std::size_t> count(chunks, 0);
  const float min_cos = std::cos(p.icp_max_angle);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks), [&](const tbb::blocked_range<std::size_t>& r) {
    points::Neighbor nb;
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      for (std::size_t i = c * kChunk; i < std::min(src.size(), (c + 1) * kChunk); ++i) {
        const Vec3f q = acc.apply(src[i]);
        if (!index.nearest(q, p.icp_max_dist, nb)) continue;
        const Vec3f& tn = tgt.normals[nb.index];
        if (!src_n.empty() && acc.rotate(src_n[i]).dot(tn) < min_cos) continue;
        part[c].add(q.cast<double>(), tgt.positions[nb.index].cast<double>(), tn.cast<double>(), pivot);
        ++count[c];
      }
    }
  });
  IcpSystem sys;
  matches = 0;
  for (std::size_t c = 0; c < chunks; ++c) {
    sys.merge(part[c]);
    matches += count[c];
  }
  return sys;
}

IcpOutcome runIcp(const std::vector<Vec3f>& src, const std::vector<Vec3f>& src_n, const PointCloud& tgt, const FusionParams& p) {
  IcpOutcome out;
  const auto index = points::GridIndex::forNearest(tgt.positions, p.icp_max_dist);
  const Aabb box = boundsOf(tgt.positions);
  IcpSolveParams solve = p.solve;
  solve.rotation_scale = std::max(0.1, 0.5 * static_cast<double>(box.size().norm()));
  Pose acc;
  std::size_t matches = 0;
  for (int it = 0; it < p.icp_iterations; ++it) {
    Vec3d pivot = Vec3d::Zero();
    for (const auto& s : src) pivot += acc.apply(s).cast<double>();
    pivot /= static_cast<double>(src.size());
    const IcpSystem sys = accumulate(src, src_n, acc, tgt, index, pivot, p, matches);
    const IcpStep step = solveIcpStep(sys, pivot, solve);
    out.rms = step.rms;
    if (!step.ok) {
      out.reason = step.reason;
      break;
    }
    acc = step.delta * acc;
    ++out.steps;
    if (step.delta.t.norm() < p.icp_converged && Pose().rotationAngleTo(step.delta) < p.icp_converged) break;
    if (it + 1 == p.icp_iterations) out.reason = "iteration limit";
  }
  if (out.steps > 0 && (acc.t.norm() > p.max_correction_translation || Pose().rotationAngleTo(acc) > p.max_correction_rotation)) {
    out.reason = "total correction beyond the limits";
    out.steps = 0;
    acc = Pose();
  }
  out.ok = out.steps > 0;
  out.correction = acc;
  accumulate(src, src_n, acc, tgt, index, Vec3d::Zero(), p, matches);
  out.inliers = src.empty() ? 0.0 : static_cast<double>(matches) / static_cast<double>(src.size());
  return out;
}

}  // namespace

FusionResult fuseObject(const PointCloud& geometry, const PointCloud& segment, const Pose& pose, const FusionParams& p) {
  geometry.validate("fuseObject geometry");
  segment.validate("fuseObject segment");
  if (geometry.empty() && segment.empty()) throw InvalidArgument("fuseObject: model and segment are both empty");
  if (const auto bad = firstNonFinite(geometry); bad >= 0) throw InvalidArgument("fuseObject: model point " + std::to_string(bad) + " is not finite");
  if (const auto bad = firstNonFinite(segment); bad >= 0) throw InvalidArgument("fuseObject: segment point " + std::to_string(bad) + " is not finite");
  if (p.icp_iterations < 0 || p.icp_iterations > 1000) throw InvalidArgument("fuseObject: icp_iterations must be in 0..1000");
  if (!(p.icp_max_dist > 0.f) || !std::isfinite(p.icp_max_dist)) throw InvalidArgument("fuseObject: icp_max_dist must be finite and > 0");

  FusionResult res;
  res.points_before = geometry.size();
  res.points_segment = segment.size();
  PointCloud model = orientedCopy(geometry);
  ensureNormals(model);

  // The segment in the object frame.
  PointCloud seg = orientedCopy(transformed(segment, pose.inverse()));
  const bool big_enough = seg.size() >= p.min_segment_points || model.empty();
  if (big_enough && p.scan_spacing > 0.f && p.scan_spacing < 0.5f * p.surface.spacing && !seg.empty())
    seg = points::poissonDisk(seg, {p.surface.spacing, p.surface.seed});
  const bool seg_had_normals = seg.hasNormals();
  ensureNormals(seg);

  PointCloud merged = model;
  if (big_enough) {
    if (!model.empty() && !seg.empty() && p.icp_iterations > 0) {
      const IcpOutcome icp = runIcp(seg.positions, seg_had_normals ? seg.normals : std::vector<Vec3f>{}, model, p);
      res.icp_ok = icp.ok;
      res.icp_reason = icp.reason;
      res.icp_iterations = icp.steps;
      res.icp_rms = icp.rms;
      res.icp_inliers = icp.inliers;
      res.correction = icp.correction;
      if (icp.ok) seg = transformed(seg, icp.correction);
    }
    if (res.icp_ok || model.empty() || p.icp_iterations == 0 || res.icp_inliers >= p.min_merge_inliers) {
      merged = concatenate(model, seg);
      res.merged = true;
    } else {
      res.icp_reason += "; segment not merged (" + std::to_string(res.icp_inliers) + " inliers)";
    }
  } else {
    res.icp_reason = "segment too small (" + std::to_string(segment.size()) + " points)";
  }
  res.refined_pose = pose * res.correction.inverse();

  const vdb::SurfaceResult surf = vdb::fitSurface(merged, p.surface);
  res.surface_ok = surf.ok;
  res.surface_reason = surf.reason;
  res.surface_coverage = surf.coverage;
  res.geometry = surf.surface;
  res.points_after = res.geometry.size();
  return res;
}

}  // namespace rescan::transfer
