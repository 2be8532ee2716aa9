#include "engine/core/model.h"

#include <algorithm>
#include <set>

#include "engine/core/error.h"

namespace rescan {

const Placement* Arrangement::find(std::int32_t uid) const {
  for (const auto& p : placements)
    if (p.uid == uid) return &p;
  return nullptr;
}

const ObjectModel* TemporalModel::find(std::int32_t uid) const {
  auto it = std::lower_bound(objects.begin(), objects.end(), uid,
                             [](const ObjectModel& o, std::int32_t u) { return o.uid < u; });
  return (it != objects.end() && it->uid == uid) ? &*it : nullptr;
}

namespace {
// The largest uid an object may have. nextUid() adds one to the largest uid, so uids stay far below the
// int32 limit: over 10^9 objects can be added before it is reached (docs/stages.md, "Scene representation
// and the first model").
constexpr std::int32_t kMaxUid = (1 << 30) - 1;
}  // namespace

void TemporalModel::validate() const {
  for (const std::int32_t c : static_classes)
    if (c < 0) throw InvalidArgument("model: static class id " + std::to_string(c) + " is negative");
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].uid < 0) throw InvalidArgument("model: object uid " + std::to_string(objects[i].uid) + " is negative");
    if (objects[i].uid > kMaxUid)
      throw InvalidArgument("model: object uid " + std::to_string(objects[i].uid) + " is above the largest uid " +
                            std::to_string(kMaxUid) + " (room is kept for the objects later steps add)");
    if (objects[i].class_id < 0)
      throw InvalidArgument("model: object " + std::to_string(objects[i].uid) + " has the negative class id " +
                            std::to_string(objects[i].class_id));
    if (i > 0 && objects[i].uid <= objects[i - 1].uid)
      throw InvalidArgument("model: object uids not strictly increasing at uid " + std::to_string(objects[i].uid));
    objects[i].geometry.validate("model: object " + std::to_string(objects[i].uid) + " geometry");
  }
  for (std::size_t a = 0; a < arrangements.size(); ++a) {
    const auto& arr = arrangements[a];
    if (a > 0 && arr.step <= arrangements[a - 1].step)
      throw InvalidArgument("model: arrangement steps not increasing at step " + std::to_string(arr.step));
    std::set<std::int32_t> seen;
    for (const auto& p : arr.placements) {
      if (!find(p.uid))
        throw InvalidArgument("model: step " + std::to_string(arr.step) + " places unknown uid " + std::to_string(p.uid));
      if (!seen.insert(p.uid).second)
        throw InvalidArgument("model: step " + std::to_string(arr.step) + " places uid " + std::to_string(p.uid) + " twice");
    }
  }
}

}  // namespace rescan
