// Model update (Rescan section 3.6): fusion of every placed dynamic object, new objects for unexplained
// connected pieces of the scan, the new arrangement appended. Removed objects keep their geometry and
// their past placements (they are simply absent from the new arrangement), as in the paper's model.
#include "engine/transfer/model_update.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <string>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/grid_index.h"
#include "engine/transfer/reidentify.h"
#include "engine/transfer/transfer.h"

namespace rescan::transfer {
namespace {

void setLabels(PointCloud& g, const ObjectModel& o) {
  g.class_id.assign(g.size(), o.class_id);
  g.instance_id.assign(g.size(), o.uid);
}

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

// Connected components of `points` (edges between points closer than radius), each a list of indices
// into `points`, ascending; components ordered by their smallest index.
std::vector<std::vector<std::uint32_t>> components(const std::vector<Vec3f>& points, float radius) {
  std::vector<std::uint32_t> parent(points.size());
  std::iota(parent.begin(), parent.end(), 0u);
  if (!points.empty()) {
    const points::GridIndex index(points, radius);
    std::vector<points::Neighbor> nb;
    for (std::uint32_t i = 0; i < points.size(); ++i) {
      index.radius(points[i], radius, nb);
      for (const auto& q : nb) {
        const std::uint32_t a = findRoot(parent, i), b = findRoot(parent, q.index);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);  // the root is always the smallest index
      }
    }
  }
  std::map<std::uint32_t, std::vector<std::uint32_t>> groups;
  for (std::uint32_t i = 0; i < points.size(); ++i) groups[findRoot(parent, i)].push_back(i);
  std::vector<std::vector<std::uint32_t>> out;
  out.reserve(groups.size());
  for (auto& [root, members] : groups) out.push_back(std::move(members));
  return out;
}

// Components whose floor footprints overlap (stacked parts of one object) merged, see UpdateParams; each
// merged component's indices ascending, components ordered by their smallest index.
std::vector<std::vector<std::uint32_t>> stacked(std::vector<std::vector<std::uint32_t>> comps, const std::vector<Vec3f>& points,
                                                const UpdateParams& p) {
  if (!(p.stack_overlap > 0.f)) return comps;
  struct Foot {
    std::size_t comp;
    float x0, x1, z0, z1;
    float area() const { return (x1 - x0) * (z1 - z0); }
  };
  std::vector<Foot> feet;
  for (std::size_t c = 0; c < comps.size(); ++c) {
    if (comps[c].size() < p.stack_min_points) continue;
    Foot f{c, std::numeric_limits<float>::max(), std::numeric_limits<float>::lowest(), std::numeric_limits<float>::max(),
           std::numeric_limits<float>::lowest()};
    for (const auto i : comps[c]) {
      f.x0 = std::min(f.x0, points[i].x());
      f.x1 = std::max(f.x1, points[i].x());
      f.z0 = std::min(f.z0, points[i].z());
      f.z1 = std::max(f.z1, points[i].z());
    }
    f.x0 -= p.component_radius;
    f.x1 += p.component_radius;
    f.z0 -= p.component_radius;
    f.z1 += p.component_radius;
    feet.push_back(f);
  }
  std::vector<std::uint32_t> parent(comps.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (std::size_t a = 0; a < feet.size(); ++a)
    for (std::size_t b = a + 1; b < feet.size(); ++b) {
      const Foot &fa = feet[a], &fb = feet[b];
      const float w = std::min(fa.x1, fb.x1) - std::max(fa.x0, fb.x0), h = std::min(fa.z1, fb.z1) - std::max(fa.z0, fb.z0);
      if (w <= 0.f || h <= 0.f || w * h < p.stack_overlap * std::min(fa.area(), fb.area())) continue;
      const std::uint32_t ra = findRoot(parent, static_cast<std::uint32_t>(fa.comp));
      const std::uint32_t rb = findRoot(parent, static_cast<std::uint32_t>(fb.comp));
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    }
  std::map<std::uint32_t, std::vector<std::uint32_t>> groups;
  for (std::uint32_t c = 0; c < comps.size(); ++c) {
    auto& g = groups[findRoot(parent, c)];
    g.insert(g.end(), comps[c].begin(), comps[c].end());
  }
  std::vector<std::vector<std::uint32_t>> out;
  out.reserve(groups.size());
  for (auto& [root, members] : groups) {
    std::sort(members.begin(), members.end());
    out.push_back(std::move(members));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });
  return out;
}

PointCloud orientedSubset(const PointCloud& scan, std::span<const std::uint32_t> idx) {
  PointCloud c;
  c.positions.reserve(idx.size());
  for (const auto i : idx) c.positions.push_back(scan.positions[i]);
  if (scan.hasNormals()) {
    c.normals.reserve(idx.size());
    for (const auto i : idx) c.normals.push_back(scan.normals[i]);
  }
  if (scan.hasColors()) {  // the fused model keeps them (fuseObject)
    c.colors.reserve(idx.size());
    for (const auto i : idx) c.colors.push_back(scan.colors[i]);
  }
  return c;
}

}  // namespace

UpdateResult updateModel(const TemporalModel& previous, const PointCloud& scan, const Arrangement& arrangement,
                         const UpdateParams& p, const UpdateContext& context) {
  const PointCloud* previous_segmented = context.previous_segmented;
  previous.validate();
  scan.validate("updateModel scan");
  if (!scan.hasClasses() || !scan.hasInstances()) throw InvalidArgument("updateModel: the scan has no class_id / instance_id labels");
  if (const auto bad = firstNonFinite(scan); bad >= 0) throw InvalidArgument("updateModel: scan point " + std::to_string(bad) + " is not finite");
  if (!previous.arrangements.empty() && arrangement.step <= previous.arrangements.back().step)
    throw InvalidArgument("updateModel: arrangement step " + std::to_string(arrangement.step) + " is not after the model's last step " +
                          std::to_string(previous.arrangements.back().step));
  if (!(p.unmoved_min_merge_inliers >= 0.0) || !(p.unmoved_merge_colour >= 0.0))
    throw InvalidArgument("updateModel: unmoved_min_merge_inliers and unmoved_merge_colour must be >= 0");
  if (!(p.component_radius > 0.f) || !std::isfinite(p.component_radius))
    throw InvalidArgument("updateModel: component_radius must be finite and > 0, got " + std::to_string(p.component_radius));

  // Scan points per uid.
  std::map<std::int32_t, std::vector<std::uint32_t>> segments;
  for (std::uint32_t i = 0; i < scan.size(); ++i) {
    const std::int32_t uid = scan.instance_id[i];
    if (uid == kNoInstance) continue;
    if (!previous.find(uid)) throw InvalidArgument("updateModel: scan point " + std::to_string(i) + " has instance " + std::to_string(uid) + " which the model lacks");
    segments[uid].push_back(i);
  }

  UpdateResult res;
  res.model = previous;
  res.class_id = scan.class_id;
  res.instance_id = scan.instance_id;
  std::vector<Placement> placements = effectivePlacements(previous, arrangement, p.carry_static);

  // Unexplained pieces and the lost objects found again in them, before the fusion (below): an object found
  // again elsewhere must not fuse its points at the place it left.
  const auto placedAt = [&](std::int32_t uid) {
    return std::find_if(placements.begin(), placements.end(), [&](const Placement& pl) { return pl.uid == uid; });
  };
  std::vector<std::vector<std::uint32_t>> found;
  std::vector<PointCloud> pieces;                   // found[k]'s points
  std::vector<std::optional<Reidentified>> again;   // the lost object found in found[k], if any
  std::vector<std::pair<Vec3f, std::int32_t>> refs;  // extents and class of the dynamic objects, for new ones' class
  if (p.detect_new) {
    std::vector<std::uint32_t> unl;
    for (std::uint32_t i = 0; i < scan.size(); ++i)
      if (scan.instance_id[i] == kNoInstance) unl.push_back(i);
    std::vector<Vec3f> pts(unl.size());
    for (std::size_t k = 0; k < unl.size(); ++k) pts[k] = scan.positions[unl[k]];
    // Where the previous segmented scan had points without an instance.
    std::vector<Vec3f> lasting;
    if (p.skip_persistent && previous_segmented && previous_segmented->hasInstances())
      for (std::size_t i = 0; i < previous_segmented->size(); ++i)
        if (previous_segmented->instance_id[i] == kNoInstance) lasting.push_back(previous_segmented->positions[i]);
    const auto lasting_index = points::GridIndex::forNearest(lasting, std::max(p.persistent_radius, 1e-3f));
    const auto persistent = [&](const std::vector<std::uint32_t>& comp) {
      if (lasting.empty()) return false;
      std::size_t hit = 0;
      points::Neighbor nb;
      for (const auto i : comp) hit += lasting_index.nearest(scan.positions[i], p.persistent_radius, nb);
      return double(hit) >= p.persistent_fraction * double(comp.size());
    };
    const std::size_t min_points =
        p.reidentify.enabled ? std::min(p.min_new_points, p.reidentify_min_points) : p.min_new_points;
    for (auto& comp : stacked(components(pts, p.component_radius), pts, p)) {
      if (comp.size() < min_points) continue;
      for (auto& k : comp) k = unl[k];  // scan indices
      std::vector<Vec3f> cp(comp.size());
      for (std::size_t k = 0; k < comp.size(); ++k) cp[k] = scan.positions[comp[k]];
      const Vec3f ext = yawInvariantExtents(cp);
      if (ext.x() < p.min_new_size || ext.x() > p.max_new_size || ext.z() < p.min_new_height) continue;
      if (persistent(comp)) {
        ++res.persistent_components;
        continue;
      }
      found.push_back(std::move(comp));
    }
    // The largest first when there are too many, then uids in order of the smallest scan index.
    std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
    if (found.size() > p.max_new_objects) found.resize(p.max_new_objects);
    std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.front() < b.front(); });

    // Reference extents of the existing dynamic objects, for the class of a new one.
    for (const auto& o : previous.objects)
      if (!previous.isStatic(o) && !o.geometry.empty()) refs.emplace_back(yawInvariantExtents(o.geometry.positions), o.class_id);

    // Lost objects: the dynamic objects with geometry that the step does not place, and (with
    // reidentify_unexplained) those it places where no scan point is theirs: kept where the scan shows
    // nothing of them, they may be the unexplained piece elsewhere. After them (reidentify_poor_score),
    // those it places on a poor score where their model does not explain their points, laid on clutter or
    // on another object of a like shape: an object without a place is the likelier owner of a piece.
    const auto misplaced = [&](const ObjectModel& o, const Placement& pl, const std::vector<std::uint32_t>& seg) {
      // Every n-th point of the segment, at most 4 x search_points of them: a share, not a count.
      const std::size_t stride = std::max<std::size_t>(1, seg.size() / (4 * p.reidentify.search_points));
      std::vector<std::uint32_t> sample;
      for (std::size_t i = 0; i < seg.size(); i += stride) sample.push_back(seg[i]);
      const PieceFit fit = explainsAt(o, orientedSubset(scan, sample), pl.pose, p.reidentify);
      const bool poor = fit.explained < p.reidentify.min_explained || (fit.colour_off && *fit.colour_off > p.reidentify.max_colour_difference);
      log::debug("updateModel: uid ", o.uid, " placed on score ", pl.score, " explains ", fit.explained, " of its ", seg.size(),
                 " points there, colour ", fit.colour_off ? std::to_string(*fit.colour_off) : std::string("-"), " off",
                 poor ? ": tried on the unexplained pieces" : "");
      return poor;
    };
    std::vector<std::int32_t> lost;
    if (p.reidentify.enabled)
      for (const auto& o : previous.objects)
        if (!previous.isStatic(o) && !o.geometry.empty() &&
            (placedAt(o.uid) == placements.end() || (p.reidentify_unexplained && !segments.count(o.uid))))
          lost.push_back(o.uid);
    // Placed on a poor score, with points: the candidates of the second round, each admitted once the
    // cheap gates pass (is it misplaced? asked once per step).
    std::vector<std::int32_t> poorly_placed;
    if (p.reidentify.enabled)
      for (const auto& o : previous.objects)
        if (const auto at = placedAt(o.uid); !previous.isStatic(o) && !o.geometry.empty() && at != placements.end() &&
                                             at->score < p.reidentify_poor_score && segments.count(o.uid))
          poorly_placed.push_back(o.uid);
    std::map<std::int32_t, bool> misplaced_of;
    const auto admit = [&](std::int32_t uid) {
      auto it = misplaced_of.find(uid);
      if (it == misplaced_of.end())
        it = misplaced_of.emplace(uid, misplaced(*previous.find(uid), *placedAt(uid), segments.at(uid))).first;
      return it->second;
    };
    // Each piece tried in turn on the lost objects, then on the poorly placed ones (one that takes a piece is
    // not tried on the next).
    for (const auto& comp : found) {
      pieces.push_back(orientedSubset(scan, comp));
      again.push_back(reidentifyPiece(previous, lost, pieces.back(), p.reidentify));
      if (!again.back()) again.back() = reidentifyPiece(previous, poorly_placed, pieces.back(), p.reidentify, admit);
      if (again.back()) {
        std::erase(lost, again.back()->uid);
        std::erase(poorly_placed, again.back()->uid);
      }
    }
    // A placed object found again elsewhere moved there: its points at the old place are not its (they do not
    // enter its model) and stay without an instance.
    for (const auto& a : again) {
      const auto seg = a ? segments.find(a->uid) : segments.end();
      if (seg == segments.end()) continue;
      for (const auto i : seg->second) {
        res.class_id[i] = 0;
        res.instance_id[i] = kNoInstance;
      }
      segments.erase(seg);
    }
  }

  // Each object's fusion is independent: all of them in parallel into their own slots, then applied in
  // placement order (the same model and statistics on any schedule).
  struct Job {
    Placement* pl;
    ObjectModel* o;
    const std::vector<std::uint32_t>* seg;  // nullptr: no scan points
  };
  std::vector<Job> jobs;
  for (Placement& pl : placements) {
    ObjectModel& o = *std::find_if(res.model.objects.begin(), res.model.objects.end(), [&](const ObjectModel& m) { return m.uid == pl.uid; });
    if (res.model.isStatic(o) || !p.fuse) continue;
    const auto seg_it = segments.find(o.uid);
    jobs.push_back({&pl, &o, seg_it == segments.end() ? nullptr : &seg_it->second});
  }
  std::vector<FusionResult> fused(jobs.size());
  std::vector<double> seconds(jobs.size(), 0.0);
  const auto isUnmoved = [&](std::int32_t uid) {
    return std::find(context.unmoved_uids.begin(), context.unmoved_uids.end(), uid) != context.unmoved_uids.end();
  };
  FusionParams unmoved_fusion = p.fusion;
  unmoved_fusion.min_merge_inliers = std::min(p.fusion.min_merge_inliers, p.unmoved_min_merge_inliers);
  tbb::parallel_for(std::size_t{0}, jobs.size(), [&](std::size_t j) {
    if (!jobs[j].seg) return;
    const auto t0 = std::chrono::steady_clock::now();
    const PointCloud seg = orientedSubset(scan, *jobs[j].seg);
    bool lenient = isUnmoved(jobs[j].o->uid);
    if (lenient) {
      const auto model_colour = meanColour(jobs[j].o->geometry), seg_colour = meanColour(seg);
      lenient = model_colour && seg_colour && (*model_colour - *seg_colour).norm() <= p.unmoved_merge_colour;
    }
    fused[j] = fuseObject(jobs[j].o->geometry, seg, jobs[j].pl->pose, lenient ? unmoved_fusion : p.fusion);
    seconds[j] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  for (std::size_t j = 0; j < jobs.size(); ++j) {
    Placement& pl = *jobs[j].pl;
    ObjectModel& o = *jobs[j].o;
    ObjectFusionStats st;
    st.uid = o.uid;
    st.points_before = st.points_after = o.geometry.size();
    if (!jobs[j].seg) {
      st.note = "no scan points";
      res.objects.push_back(st);
      continue;
    }
    const FusionResult& fr = fused[j];
    o.geometry = fr.geometry;
    setLabels(o.geometry, o);
    const bool unmoved = isUnmoved(o.uid);
    if (p.refine_poses && fr.icp_ok && !unmoved) pl.pose = fr.refined_pose;
    st.points_segment = jobs[j].seg->size();
    st.points_after = o.geometry.size();
    st.icp_ok = fr.icp_ok;
    st.merged = fr.merged;
    st.surface_ok = fr.surface_ok;
    st.note = fr.icp_reason.empty() ? fr.surface_reason : fr.icp_reason + (fr.surface_reason.empty() ? "" : "; " + fr.surface_reason);
    st.seconds = seconds[j];
    log::debug("updateModel: uid ", o.uid, unmoved ? " (unmoved)" : "", ": segment of ", st.points_segment, " points, model ",
               st.points_before, " -> ", st.points_after, " points, ICP ", fr.icp_ok ? "ok" : "refused", " (inliers ",
               fr.icp_inliers, "), ", fr.merged ? "merged" : "not merged", st.note.empty() ? "" : ": ", st.note);
    res.objects.push_back(st);
  }

  // The pieces: to the object found again in each, or a new object.
  for (std::size_t k = 0; k < found.size(); ++k) {
    const auto& comp = found[k];
    ObjectFusionStats st;
    const auto t0 = std::chrono::steady_clock::now();
    const PointCloud& seg = pieces[k];
    if (const auto& found_again = again[k]) {
      ObjectModel& o = *std::find_if(res.model.objects.begin(), res.model.objects.end(), [&](const ObjectModel& m) { return m.uid == found_again->uid; });
      st.uid = o.uid;
      st.points_before = o.geometry.size();
      Pose pose = found_again->pose;
      if (p.fuse) {
        const FusionResult fr = fuseObject(o.geometry, seg, pose, p.fusion);
        o.geometry = fr.geometry;
        setLabels(o.geometry, o);
        if (p.refine_poses && fr.icp_ok) pose = fr.refined_pose;
        st.icp_ok = fr.icp_ok;
        st.merged = fr.merged;
        st.surface_ok = fr.surface_ok;
        st.note = fr.icp_reason.empty() ? fr.surface_reason : fr.icp_reason;
      }
      if (const auto was = placedAt(o.uid); was != placements.end()) placements.erase(was);
      placements.push_back(Placement{o.uid, pose, p.new_object_score});
      res.reidentified_uids.push_back(o.uid);
      for (const auto i : comp) {
        res.class_id[i] = o.class_id;
        res.instance_id[i] = o.uid;
      }
      st.points_segment = seg.size();
      st.points_after = o.geometry.size();
      st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      res.objects.push_back(st);
      continue;
    }
    if (comp.size() < p.min_new_points) continue;
    const Eigen::Vector2d centre = floorCentroid(seg.positions);
    const Pose pose = Pose::floor(centre.x(), centre.y(), 0.0);
    const FusionResult fr = fuseObject(PointCloud{}, seg, pose, p.fusion);

    ObjectModel o;
    o.uid = res.model.nextUid();
    const Vec3f ext = yawInvariantExtents(seg.positions);
    o.class_id = p.fallback_class;
    float best = p.class_match_tolerance;
    for (const auto& [e, cls] : refs) {
      const float d = (e - ext).norm();
      if (d < best) {
        best = d;
        o.class_id = cls;
      }
    }
    o.geometry = fr.geometry;
    setLabels(o.geometry, o);
    res.model.objects.push_back(o);  // nextUid is above every uid: the list stays sorted
    placements.push_back(Placement{o.uid, pose, p.new_object_score});
    res.new_uids.push_back(o.uid);
    for (const auto i : comp) {
      res.class_id[i] = o.class_id;
      res.instance_id[i] = o.uid;
    }
    st.uid = o.uid;
    st.is_new = true;
    st.points_segment = seg.size();
    st.points_after = o.geometry.size();
    st.merged = fr.merged;
    st.surface_ok = fr.surface_ok;
    st.note = fr.surface_reason;
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.objects.push_back(st);
  }

  Arrangement next;
  next.step = arrangement.step;
  next.scan = arrangement.scan;
  next.placements = std::move(placements);
  std::sort(next.placements.begin(), next.placements.end(), [](const Placement& a, const Placement& b) { return a.uid < b.uid; });
  res.model.arrangements.push_back(std::move(next));
  std::sort(res.objects.begin(), res.objects.end(), [](const auto& a, const auto& b) { return a.uid < b.uid; });
  res.model.validate();
  return res;
}

PointCloud composeModel(const TemporalModel& model, std::int32_t step) {
  const Arrangement* arr = nullptr;
  for (const auto& a : model.arrangements)
    if (a.step == step) arr = &a;
  if (!arr) throw InvalidArgument("composeModel: the model has no arrangement for step " + std::to_string(step));
  bool normals = true;
  std::size_t total = 0;
  for (const auto& pl : arr->placements) {
    const ObjectModel* o = model.find(pl.uid);
    if (!o) throw InvalidArgument("composeModel: placement of unknown uid " + std::to_string(pl.uid));
    normals = normals && (o->geometry.hasNormals() || o->geometry.empty());
    total += o->geometry.size();
  }
  PointCloud out;
  out.positions.reserve(total);
  if (normals) out.normals.reserve(total);
  out.class_id.reserve(total);
  out.instance_id.reserve(total);
  for (const auto& pl : arr->placements) {
    const ObjectModel& o = *model.find(pl.uid);
    for (std::size_t i = 0; i < o.geometry.size(); ++i) {
      out.positions.push_back(pl.pose.apply(o.geometry.positions[i]));
      if (normals) out.normals.push_back(pl.pose.rotate(o.geometry.normals[i]));
      out.class_id.push_back(o.class_id);
      out.instance_id.push_back(o.uid);
    }
  }
  return out;
}

}  // namespace rescan::transfer
