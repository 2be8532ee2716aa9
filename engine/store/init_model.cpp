// The first temporal model M_0 from the segmented first scan S_0 (Rescan section 3: "the input to the first
// step is a scan with a full instance segmentation"; docs/stages.md, "Scene representation and the first
// model"). Each instance becomes an object; dynamic objects get their own frame on the floor so later steps
// search (x, z, yaw) about it.
#include "engine/store/init_model.h"

#include <map>
#include <vector>

#include "engine/core/error.h"
#include "engine/points/normals.h"

namespace rescan::store {

InitResult initModel(const PointCloud& given, const std::string& scan_name, const InitParams& params) {
  const std::string what = "initModel: scan '" + scan_name + "'";
  if (!given.hasClasses()) throw InvalidArgument(what + " has no class_id attribute (a segmented scan is required)");
  if (!given.hasInstances()) throw InvalidArgument(what + " has no instance_id attribute (a segmented scan is required)");
  given.validate(what);

  InitResult result;
  // Normals in the room's context, before the objects are cut out of it: an object alone has no room
  // around it to tell its open side (points/normals.h), so its normals would face its own centre.
  PointCloud with_normals;
  if (!given.hasNormals() && !given.empty()) {
    with_normals = given;
    points::estimateNormals(with_normals);
    result.normals_estimated = true;
  }
  const PointCloud& scan = result.normals_estimated ? with_normals : given;
  // Instance id -> point indices, in increasing id (so objects come out sorted by uid).
  std::map<std::int32_t, std::vector<std::uint32_t>> members;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const std::int32_t inst = scan.instance_id[i];
    if (inst < 0) {  // kNoInstance (and any other negative value) = not part of an object
      ++result.unassigned_points;
      continue;
    }
    members[inst].push_back(static_cast<std::uint32_t>(i));
  }

  TemporalModel& model = result.model;
  model.classes = params.classes;
  model.static_classes = params.static_classes;
  Arrangement arr;
  arr.step = 0;
  arr.scan = scan_name;

  for (const auto& [uid, idx] : members) {
    if (idx.size() < params.min_points) {
      ++result.dropped_instances;
      continue;
    }
    // Majority class; std::map iterates ids in increasing order and only a strictly larger count
    // replaces the leader, so ties go to the smallest id.
    std::map<std::int32_t, std::size_t> votes;
    for (auto i : idx) ++votes[scan.class_id[i]];
    std::int32_t best = votes.begin()->first;
    std::size_t best_n = 0;
    for (const auto& [c, n] : votes)
      if (n > best_n) {
        best = c;
        best_n = n;
      }
    if (votes.size() > 1) ++result.mixed_class_instances;

    ObjectModel obj;
    obj.uid = uid;
    obj.class_id = best;
    obj.geometry = subset(scan, idx);  // every attribute kept, including per-point class and instance

    Placement pl;
    pl.uid = uid;
    pl.score = 1.0;
    if (!model.isStatic(obj)) {
      // Centre on the x-z centroid (accumulated in double); keep the height so y = 0 stays the floor.
      double sx = 0.0, sz = 0.0;
      for (const auto& p : obj.geometry.positions) {
        sx += p.x();
        sz += p.z();
      }
      const double cx = sx / static_cast<double>(idx.size());
      const double cz = sz / static_cast<double>(idx.size());
      for (auto& p : obj.geometry.positions) {
        p.x() = static_cast<float>(static_cast<double>(p.x()) - cx);
        p.z() = static_cast<float>(static_cast<double>(p.z()) - cz);
      }
      pl.pose = Pose::floor(cx, cz, 0.0);
    }  // static: scan coordinates, identity placement
    model.objects.push_back(std::move(obj));
    arr.placements.push_back(pl);
  }
  model.arrangements.push_back(std::move(arr));
  // The checks loadModel makes (through TemporalModel::validate), so init never writes a store that the
  // loader refuses; the message names the scan.
  try {
    model.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(what + ": " + e.what());
  }
  for (const std::int32_t c : scan.class_id)
    if (!model.classes.contains(c)) result.unknown_classes.insert(c);
  return result;
}

}  // namespace rescan::store
