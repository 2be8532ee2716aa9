// One inductive step (see step.h): the stages in paper order, timed, with unmoved objects and static
// structure labelled from the previous segmented scan (the no-motion baseline's source) and everything
// that moved from its model geometry at the new pose.
#include "engine/pipeline/step.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <span>
#include <unordered_map>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/arrange/placements.h"
#include "engine/gpu/context.h"
#include "engine/points/colour_gain.h"
#include "engine/points/floor_cell.h"
#include "engine/points/normals.h"
#include "engine/points/spacing.h"

namespace rescan::pipeline {

std::string_view outputFrameName(OutputFrame frame) { return frame == OutputFrame::kModel ? "model" : "scan"; }

PointCloud segmentedIn(const StepResult& result, const PointCloud& scan, OutputFrame frame) {
  if (frame == OutputFrame::kModel || !result.registration.applied) return result.segmented;
  if (scan.size() != result.segmented.size())
    throw InvalidArgument("pipeline::segmentedIn: " + std::to_string(result.segmented.size()) + " segmented points for a scan of " +
                          std::to_string(scan.size()));
  PointCloud out = scan;
  out.class_id = result.segmented.class_id;
  out.instance_id = result.segmented.instance_id;
  return out;
}

std::string_view changeKindName(ChangeKind kind) {
  switch (kind) {
    case ChangeKind::kUnchanged: return "unchanged";
    case ChangeKind::kMoved: return "moved";
    case ChangeKind::kAppeared: return "appeared";
    case ChangeKind::kDisappeared: return "disappeared";
    case ChangeKind::kSeen: return "seen";
  }
  return "unchanged";
}

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool unmoved(const Placement& before, const Placement& after, const StepParams& p) {
  return arrange::withinMotion(before.pose, after.pose, p.unmoved_distance, p.unmoved_yaw);
}

// The labels source for transfer: per placed object either its own points in the previous segmented scan
// (scan frame, identity pose) when it is static or did not move, or its model geometry at the new pose.
struct TransferSource {
  TemporalModel model;
  Arrangement arrangement;
  std::vector<std::uint8_t> kept;  // per placement of `arrangement`: 1 = from the previous scan
};

// The model's static structure (walls, floor) at its placements in `arrangement`, with its colours: never
// fused, so in the first scan's colour balance; what colour balance measures against.
PointCloud staticSurfaces(const TemporalModel& model, const Arrangement& arrangement) {
  PointCloud out;
  for (const Placement& pl : arrangement.placements) {
    const ObjectModel* o = model.find(pl.uid);
    if (!o || !model.isStatic(*o) || !o->geometry.hasColors()) continue;
    for (std::size_t i = 0; i < o->geometry.size(); ++i) {
      out.positions.push_back(pl.pose.apply(o->geometry.positions[i]));
      out.colors.push_back(o->geometry.colors[i]);
    }
  }
  return out;
}

TransferSource transferSource(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                              const PointCloud* previous_scan, const StepParams& params) {
  TransferSource src;
  src.model.classes = model.classes;
  src.model.static_classes = model.static_classes;
  src.arrangement.step = chosen.step;
  src.arrangement.scan = chosen.scan;
  std::unordered_map<std::int32_t, std::vector<std::uint32_t>> points_of;
  if (previous_scan && params.keep_unmoved_labels) {
    const auto& inst = previous_scan->instance_id;
    for (std::size_t i = 0; i < inst.size(); ++i)
      if (inst[i] != kNoInstance) points_of[inst[i]].push_back(static_cast<std::uint32_t>(i));
  }
  for (const Placement& pl : chosen.placements) {
    const ObjectModel* obj = model.find(pl.uid);
    if (!obj) throw InvalidArgument("pipeline::runStep: the arrangement places uid " + std::to_string(pl.uid) +
                                    " which the model lacks");
    const Placement* before = previous.find(pl.uid);
    const auto it = points_of.find(pl.uid);
    const bool keep = it != points_of.end() && before && (model.isStatic(*obj) || unmoved(*before, pl, params));
    ObjectModel o{.uid = obj->uid, .class_id = obj->class_id, .geometry = {}};
    Placement p = pl;
    if (keep) {
      auto geometryOnly = [](PointCloud c) {  // positions and normals; labels come from the placement
        c.class_id.clear();
        c.instance_id.clear();
        c.colors.clear();
        c.radius.clear();
        return c;
      };
      o.geometry = geometryOnly(subset(*previous_scan, it->second));
      // Also what the model holds of it at the chosen pose: the parts the previous scan missed (a new
      // viewpoint sees a desk's far side) are explained by the object, not left to become a new object.
      o.geometry = concatenate(o.geometry, geometryOnly(transformed(obj->geometry, pl.pose)));
      p.pose = Pose::identity();
    } else {
      o.geometry = obj->geometry;
    }
    src.model.objects.push_back(std::move(o));
    src.arrangement.placements.push_back(p);
    src.kept.push_back(keep ? 1 : 0);
  }
  src.model.arrangements.push_back(src.arrangement);
  return src;
}

// The floor cells (`cell` metres) holding one of `points`, sorted and unique.
std::vector<std::uint64_t> floorCells(std::span<const Vec3f> points, double cell) {
  std::vector<std::uint64_t> cells(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) cells[i] = points::floorCell(points[i], cell);
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return cells;
}

// Per uid of `uids`: the share of the floor cells holding a point of `segmented` labelled with it that also
// hold a point of `before` (sorted cells); 1 for a uid without points. One pass over the scan.
std::unordered_map<std::int32_t, double> footprintsSeenBefore(const PointCloud& segmented, const std::vector<std::int32_t>& uids,
                                                              const std::vector<std::uint64_t>& before_cells, double cell) {
  std::unordered_map<std::int32_t, std::vector<Vec3f>> points_of;
  for (const std::int32_t uid : uids) points_of[uid];
  for (std::size_t i = 0; i < segmented.size(); ++i)
    if (const auto it = points_of.find(segmented.instance_id[i]); it != points_of.end()) it->second.push_back(segmented.positions[i]);
  std::unordered_map<std::int32_t, double> out;
  for (const auto& [uid, pts] : points_of) {
    const std::vector<std::uint64_t> cells = floorCells(pts, cell);
    const auto seen = std::count_if(cells.begin(), cells.end(), [&](std::uint64_t c) { return std::binary_search(before_cells.begin(), before_cells.end(), c); });
    out[uid] = cells.empty() ? 1.0 : static_cast<double>(seen) / static_cast<double>(cells.size());
  }
  return out;
}

// `segmented` (the new scan's final labels) and `previous_scan`, both in the model's frame, tell appeared from
// seen; without either every new object appeared.
std::vector<ObjectChange> changesBetween(const TemporalModel& before_model, const Arrangement& before,
                                         const TemporalModel& after_model, const Arrangement& after, const PointCloud* segmented,
                                         const PointCloud* previous_scan, const StepParams& params) {
  std::vector<ObjectChange> out;
  auto dynamicClass = [](const TemporalModel& m, std::int32_t uid, std::int32_t& cls) {
    const ObjectModel* o = m.find(uid);
    if (!o || m.isStatic(*o)) return false;
    cls = o->class_id;
    return true;
  };
  const auto between = [&](ObjectChange& c, const Placement& b, const Placement& a) {
    c.from = FloorPlace::of(b.pose);
    c.to = FloorPlace::of(a.pose);
    c.distance = b.pose.floorDistanceTo(a.pose);
    c.yaw_deg = arrange::yawDelta(b.pose, a.pose) * 180.0 / std::numbers::pi;
    c.kind = unmoved(b, a, params) ? ChangeKind::kUnchanged : ChangeKind::kMoved;
  };
  for (const Placement& b : before.placements) {
    std::int32_t cls = 0;
    if (!dynamicClass(before_model, b.uid, cls)) continue;
    ObjectChange c{.uid = b.uid, .class_id = cls};
    if (const Placement* a = after.find(b.uid)) {
      between(c, b, *a);
    } else {
      c.from = FloorPlace::of(b.pose);
      c.kind = ChangeKind::kDisappeared;
    }
    out.push_back(c);
  }
  // The latest placement of `uid` in the arrangements before `before`, or null.
  const auto earlier = [&](std::int32_t uid) -> const Placement* {
    const Placement* found = nullptr;
    std::int32_t at = -1;
    for (const Arrangement& arr : before_model.arrangements)
      if (arr.step < before.step && arr.step > at)
        if (const Placement* p = arr.find(uid)) found = p, at = arr.step;
    return found;
  };
  std::vector<ObjectChange> fresh;  // objects no arrangement placed before
  for (const Placement& a : after.placements) {
    std::int32_t cls = 0;
    if (before.find(a.uid) || !dynamicClass(after_model, a.uid, cls)) continue;
    ObjectChange c{.uid = a.uid, .class_id = cls, .kind = ChangeKind::kAppeared, .to = FloorPlace::of(a.pose)};
    if (const Placement* b = earlier(a.uid)) {
      between(c, *b, a);
      out.push_back(c);
    } else {
      fresh.push_back(c);
    }
  }
  if (!fresh.empty() && segmented && previous_scan && params.seen_fraction > 0.0 && segmented->hasInstances()) {
    std::vector<std::int32_t> uids;
    for (const ObjectChange& c : fresh) uids.push_back(c.uid);
    const auto seen = footprintsSeenBefore(*segmented, uids, floorCells(previous_scan->positions, params.seen_cell), params.seen_cell);
    for (ObjectChange& c : fresh) {
      c.seen_before = seen.at(c.uid);
      if (c.seen_before < params.seen_fraction) c.kind = ChangeKind::kSeen;
    }
  }
  out.insert(out.end(), fresh.begin(), fresh.end());
  std::sort(out.begin(), out.end(), [](const ObjectChange& x, const ObjectChange& y) { return x.uid < y.uid; });
  return out;
}

// The parameters at the scan's density (StepParams::link_spacings).
StepParams atSpacing(const StepParams& given, double spacing) {
  StepParams p = given;
  const auto link = [&](float& radius) { radius = std::max(radius, static_cast<float>(given.link_spacings * spacing)); };
  link(p.fill.grow_link);
  link(p.update.component_radius);
  p.stay.still_distance = std::max(p.stay.still_distance, given.link_spacings * spacing);
  // The smoothing graph's k-NN search on a grid of three spacings (the neighbours are the same for any
  // cell; at 0.43 cm spacing its default 5 cm cell made every query visit hundreds of points).
  if (spacing > 0.0) p.smooth.index_cell = static_cast<float>(3.0 * spacing);
  p.update.fusion.scan_spacing = static_cast<float>(spacing);
  for (std::size_t* count : {&p.update.min_new_points, &p.update.reidentify_min_points, &p.update.stack_min_points,
                             &p.update.fusion.min_segment_points, &p.transfer.static_fill_min_points, &p.fill.grow_max_points, &p.fill.skin_min_points,
                             &p.vanish.min_points})
    *count = points::countAtSpacing(*count, given.count_spacing, spacing);
  return p;
}

}  // namespace

StepResult runStep(const StepInput& input, gpu::Context* ctx, const StepParams& given) {
  if (!input.model || !input.scan) throw InvalidArgument("pipeline::runStep: model and scan are required");
  const TemporalModel& model = *input.model;
  if (model.arrangements.empty()) throw InvalidArgument("pipeline::runStep: the model has no arrangement (run rescan init)");
  if (input.scan->empty()) throw InvalidArgument("pipeline::runStep: the scan '" + input.scan_name + "' has no points");
  if (input.previous_scan && given.keep_unmoved_labels &&
      (!input.previous_scan->hasInstances() || !input.previous_scan->hasClasses()))
    throw InvalidArgument("pipeline::runStep: the previous scan has no class/instance labels");
  const auto t_all = Clock::now();
  StepResult out;
  out.device = ctx ? ctx->deviceName() : "cpu";

  // The scan as the stages see it: positions and normals only (labels are never read).
  PointCloud scan = *input.scan;
  scan.class_id.clear();
  scan.instance_id.clear();
  if (!scan.hasNormals()) {
    points::estimateNormals(scan);
    out.normals_estimated = true;
  }
  auto stage = [&](const char* name) {
    if (input.on_stage) input.on_stage(name);
    return Clock::now();
  };
  // Into the model's frame first: every stage after this one assumes it.
  if (given.registration.enabled) {
    const auto t_reg = stage("register");
    out.registration = registration::registerScan(model, scan, ctx, input.scan_name, given.registration, given.statics);
    out.registration_enabled = true;
    if (out.registration.applied) scan = transformed(scan, out.registration.pose);
    out.times.push_back({"register", since(t_reg)});
  }
  // Into the first scan's colour balance (engine/points/colour_gain.h), the previous segmented scan too:
  // the stages compare colours across scans.
  std::optional<PointCloud> previous_balanced;
  if (given.colour_balance && scan.hasColors()) {
    const PointCloud reference = staticSurfaces(model, model.arrangements.back());
    out.colour_gain = points::estimateColourGain(scan, reference, given.colour_gain);
    points::removeColourGain(scan, out.colour_gain);
    if (input.previous_scan && input.previous_scan->hasColors()) {
      const points::ColourGain before = points::estimateColourGain(*input.previous_scan, reference, given.colour_gain);
      if (before.estimated) {
        previous_balanced = *input.previous_scan;
        points::removeColourGain(*previous_balanced, before);
      }
    }
  }
  const PointCloud* previous_scan = previous_balanced ? &*previous_balanced : input.previous_scan;
  out.spacing = points::medianSpacing(scan.positions, points::spacingStride(scan.size()));
  const StepParams params = atSpacing(given, out.spacing);
  const Arrangement& previous = model.arrangements.back();
  const std::int32_t step = previous.step + 1;

  auto t0 = stage("propose");
  propose::ProposeResult proposals = propose::proposePoses(model, scan, ctx, params.propose);
  out.times.push_back({"propose", since(t0)});

  t0 = stage("static");
  const arrange::StaticStructure statics =
      params.statics.oracle_from_labels ? arrange::oracleStaticMask(*input.scan, params.statics.oracle_classes)
                                        : arrange::detectStaticStructure(scan, params.statics);
  const std::vector<std::uint8_t> dynamic = arrange::dynamicMask(statics);
  out.static_points = statics.static_points;
  out.oracle_static_mask = statics.oracle_used;
  out.times.push_back({"static", since(t0)});

  t0 = stage("arrange");
  arrange::ArrangeInput ain;
  ain.scan = &scan;
  ain.dynamic_mask = dynamic;
  ain.model = &model;
  // Colour evidence of identity (engine/arrange/appearance.h): in the scores the arrangement and the
  // passes after it compare, and in the stay, rescue and lookalike passes' own tests.
  const arrange::Appearance appearance(scan, previous_scan, {}, &model);
  const ProposalSet scored = arrange::weighByColour(proposals.proposals, model, appearance, params.colour_score);
  proposals.proposals = {};  // every later pass reads the weighed copy
  ain.proposals = &scored;
  ain.previous = &previous;
  ain.step = step;
  arrange::ArrangeResult arranged = arrange::optimizeArrangement(ain, params.arrange);
  // The passes apply two of the arrangement's terms again: the intersection term (a pass never puts an
  // object where another is) and the hysteresis prior (an object stays where it was, lookalikes matched by
  // least motion). A term switched
  // off is off there too, so that an ablation row measures the idea, not only its place in the objective.
  arrange::StayParams stay = params.stay;
  stay.unmoved_distance = params.unmoved_distance;
  stay.unmoved_yaw = params.unmoved_yaw;
  arrange::RescueParams rescue = params.rescue;
  arrange::LookalikeParams lookalike = params.lookalike;
  lookalike.unmoved_distance = params.unmoved_distance;
  lookalike.unmoved_yaw = params.unmoved_yaw;
  if (!params.arrange.enabled.intersection) stay.max_overlap = rescue.max_overlap = lookalike.max_overlap = 1.0;
  if (!params.arrange.enabled.hysteresis) {  // staying where it was is the hysteresis prior too
    lookalike.least_motion = lookalike.pin_unmoved = false;
    stay.enabled = false;
  }
  if (stay.enabled) {
    arrange::StayResult stayed =
        arrange::keepStayers(model, previous, arranged.arrangement, scored, stay, &scan, previous_scan, &appearance);
    arranged.arrangement = std::move(stayed.arrangement);
    out.stayed = std::move(stayed.kept);
  }
  if (params.rescue.enabled) {
    arrange::RescueResult rescued = arrange::rescuePoorPlacements(model, previous, arranged.arrangement, scored, rescue, &appearance);
    arranged.arrangement = std::move(rescued.arrangement);
    out.rescued = std::move(rescued.rescued);
  }
  if (params.lookalike.enabled) {
    arrange::LookalikeResult matched =
        arrange::assignLookalikes(model, previous, arranged.arrangement, scored, lookalike, &appearance);
    arranged.arrangement = std::move(matched.arrangement);
    out.reassigned = std::move(matched.changed);
  }
  if (params.carry.enabled && proposals.field) {
    arrange::CarryParams cp = params.carry;
    cp.seed = params.propose.seed;
    cp.score = params.propose.score;
    cp.icp = params.propose.icp;
    cp.moved_distance = params.unmoved_distance;
    cp.moved_yaw = params.unmoved_yaw;
    const kernels::DeviceField dfield(ctx, *proposals.field);
    arrange::CarryResult carried = arrange::carryOnSupports(model, previous, arranged.arrangement, dfield, &scored, cp);
    arranged.arrangement = std::move(carried.arrangement);
    out.carried = std::move(carried.decisions);
  }
  proposals.field.reset();  // no stage after the carry pass reads the scan's field: its memory goes back now
  arrange::MoveEvidenceParams evidence = params.move_evidence;
  evidence.unmoved_distance = params.unmoved_distance;
  evidence.unmoved_yaw = params.unmoved_yaw;
  arrange::MoveEvidenceResult supported = arrange::requireMoveEvidence(model, previous, arranged.arrangement, evidence);
  arranged.arrangement = std::move(supported.arrangement);
  out.moves_refused = std::move(supported.left_out);
  arranged.arrangement.step = step;
  arranged.arrangement.scan = input.scan_name;
  out.times.push_back({"arrange", since(t0)});

  t0 = stage("transfer");
  const TransferSource src = transferSource(model, previous, arranged.arrangement, previous_scan, params);
  transfer::TransferParams tp = params.transfer;
  tp.carry_static = false;  // static placements are in the arrangement already (carried by arrange)
  const transfer::TransferResult transferred = transfer::transferLabels(scan, src.model, src.arrangement, tp);
  std::vector<std::uint8_t> kept_point(scan.size(), 0);
  {
    std::unordered_map<std::int32_t, std::uint8_t> kept_uid;
    for (std::size_t i = 0; i < src.arrangement.placements.size(); ++i)
      kept_uid[src.arrangement.placements[i].uid] = src.kept[i];
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const auto it = kept_uid.find(transferred.instance_id[i]);
      if (it != kept_uid.end() && it->second) {
        kept_point[i] = 1;
        ++out.kept_points;
      }
    }
  }
  out.times.push_back({"transfer", since(t0)});

  t0 = stage("smooth");
  std::vector<std::int32_t> instance = transferred.instance_id;
  if (params.smooth_enabled) {
    instance = transfer::smoothLabels(scan, transferred.instance_id, transferred.confidence, params.smooth).labels;
    // Unmoved objects keep the labels the previous scan gave them exactly.
    for (std::size_t i = 0; i < scan.size(); ++i)
      if (kept_point[i]) instance[i] = transferred.instance_id[i];
  }
  out.fill = transfer::fillLabels(scan, statics.is_static, model, arranged.arrangement, instance, params.fill);
  if (params.vanish.enabled && previous_scan && previous_scan->hasInstances()) {
    out.vanished = transfer::findVanished(model, arranged.arrangement, scan, instance, *previous_scan, params.vanish).vanished;
    for (const transfer::VanishedObject& v : out.vanished) {
      log::debug(input.scan_name, ": vanished: uid ", v.uid, " keeps ", v.now, " of its ", v.before, " points; ",
                 v.around_now, " points around its place (", v.around_before, " before)");
      auto& pls = arranged.arrangement.placements;
      pls.erase(std::remove_if(pls.begin(), pls.end(), [&](const Placement& p) { return p.uid == v.uid; }), pls.end());
      std::replace(instance.begin(), instance.end(), v.uid, kNoInstance);  // its few points: unlabelled
    }
  }
  out.times.push_back({"smooth", since(t0)});

  out.segmented = out.registration.applied ? transformed(*input.scan, out.registration.pose) : *input.scan;
  out.segmented.instance_id = instance;
  out.segmented.class_id = transfer::classesOf(model, instance);

  t0 = stage("update");
  if (params.update_enabled) {
    transfer::UpdateContext uc{.previous_segmented = previous_scan, .unmoved_uids = {}};
    // Every placement within the unmoved tolerance of its previous pose, whether or not the previous scan
    // showed the object (a lamp its last scan did not see, kept where it was, would otherwise take the
    // fusion's ICP yaw: a round lamp's yaw is free, and it was reported turned by 7 degrees).
    for (const Placement& pl : arranged.arrangement.placements)  // not the vanished
      if (const Placement* before = previous.find(pl.uid); before && unmoved(*before, pl, params)) uc.unmoved_uids.push_back(pl.uid);
    // Fusion takes the scan's normals, estimated ones (above, in the room's context) rather than each
    // object's own estimate, and its balanced colours. The segmented scan written out keeps the input's
    // attributes.
    const bool own = out.normals_estimated || out.colour_gain.estimated;
    PointCloud fusion_input;
    if (own) {
      fusion_input = out.segmented;
      if (out.normals_estimated) fusion_input.normals = scan.normals;
      if (out.colour_gain.estimated) fusion_input.colors = scan.colors;
    }
    transfer::UpdateResult updated = transfer::updateModel(model, own ? fusion_input : out.segmented, arranged.arrangement, params.update, uc);
    for (const std::int32_t uid : updated.reidentified_uids)
      log::debug(input.scan_name, ": found again: uid ", uid, " in a component no placed object explains");
    out.reidentified = updated.reidentified_uids;
    out.model = std::move(updated.model);
    if (updated.instance_id.size() == out.segmented.size()) {  // new objects carved out of the scan
      out.segmented.instance_id = std::move(updated.instance_id);
      out.segmented.class_id = std::move(updated.class_id);
    }
  } else {
    out.model = model;
    out.model.arrangements.push_back(arranged.arrangement);
  }
  out.arrangement = out.model.arrangements.back();
  out.times.push_back({"update", since(t0)});

  for (const std::int32_t id : out.segmented.instance_id) out.labelled_points += id != kNoInstance;
  out.changes = changesBetween(model, previous, out.model, out.arrangement, &out.segmented, previous_scan, params);
  out.seconds = since(t_all);
  const auto carried_n = std::count_if(out.carried.begin(), out.carried.end(), [](const arrange::CarryDecision& d) { return d.applied; });
  log::info("step ", step, ": ", out.changes.size(), " dynamic objects (", out.stayed.size(), " kept at their previous pose, ",
            out.rescued.size(), " re-identified, ", out.reidentified.size(), " found again, ", out.vanished.size(), " vanished, ",
            out.reassigned.size(), " matched among lookalikes, ", carried_n,
            " carried on a moved support, ", out.moves_refused.size(), " moves refused), ", out.kept_points, " of ", scan.size(), " points kept from the previous scan, ",
            out.seconds, " s");
  return out;
}

}  // namespace rescan::pipeline
