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

void TemporalModel::validate() const {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].uid < 0) throw InvalidArgument("model: object uid " + std::to_string(objects[i].uid) + " is negative");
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
