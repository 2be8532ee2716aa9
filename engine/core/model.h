#pragma once
// The temporal model M = {O, A} of Rescan section 3 (docs/stages.md, "Scene representation and the first
// model"): objects with geometry in their own frame, and one arrangement (placements of objects in that
// step's scan) per time step.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/class_table.h"
#include "engine/core/point_cloud.h"

namespace rescan {

struct ObjectModel {
  std::int32_t uid = 0;       // stable identity across steps; written as instance_idx
  std::int32_t class_id = 0;  // NYU40 id
  PointCloud geometry;        // object frame, metres; dynamic objects centred on their x-z centroid
  bool operator==(const ObjectModel&) const = default;
};

struct Placement {
  std::int32_t uid = 0;
  Pose pose;           // object frame -> scan frame
  double score = 0.0;  // proposal / arrangement score in [0, 1], higher is better
};

struct Arrangement {
  std::int32_t step = 0;   // time step index k
  std::string scan;        // the scan this arrangement explains (path as given, informational)
  std::vector<Placement> placements;  // a uid appears at most once

  const Placement* find(std::int32_t uid) const;
};

struct TemporalModel {
  ClassTable classes = ClassTable::nyu40();
  StaticClassSet static_classes = defaultStaticClasses();
  std::vector<ObjectModel> objects;        // sorted by uid, unique uids
  std::vector<Arrangement> arrangements;   // in step order

  const ObjectModel* find(std::int32_t uid) const;
  bool isStatic(const ObjectModel& o) const { return static_classes.count(o.class_id) > 0; }
  // The smallest uid above every existing one, never kPlyNoInstance (1024 means "no instance" in files).
  std::int32_t nextUid() const {
    const std::int32_t u = objects.empty() ? 0 : objects.back().uid + 1;
    return u == kPlyNoInstance ? u + 1 : u;
  }
  // Throws InvalidArgument naming the problem: unsorted or duplicate uids, an arrangement placing an
  // unknown uid or the same uid twice, steps out of order, inconsistent geometry attributes.
  void validate() const;
};

}  // namespace rescan
