// Re-identification of poorly explained placements; see rescue.h.
#include "engine/arrange/rescue.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "engine/arrange/placements.h"
#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rescan::arrange {

RescueResult rescuePoorPlacements(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                  const ProposalSet& proposals, const RescueParams& params, const Appearance* appearance) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("rescuePoorPlacements: " + what); };
  if (!(params.poor_score >= 0.0 && params.poor_score <= 1.0)) bad("poor_score must be in [0, 1]");
  if (!(params.min_score >= 0.0 && params.min_score <= 1.0)) bad("min_score must be in [0, 1]");
  if (!(params.min_gain >= 0.0 && params.min_gain <= 1.0)) bad("min_gain must be in [0, 1]");
  if (!(params.max_overlap >= 0.0 && params.max_overlap <= 1.0)) bad("max_overlap must be in [0, 1]");
  if (!(params.contact >= 0.0) || !std::isfinite(params.contact)) bad("contact must be >= 0");
  if (!(params.max_colour_off >= 0.0)) bad("max_colour_off must be >= 0");
  RescueResult res;
  res.arrangement = chosen;
  if (!params.enabled) return res;

  const auto boxOf = [&](const ObjectModel& o, const Pose& pose) { return posedBox(o, pose, params.contact); };
  // Boxes of the placed dynamic objects, by uid (kept up to date as placements change).
  std::vector<std::pair<std::int32_t, Aabb>> boxes;
  for (const Placement& p : res.arrangement.placements) {
    const ObjectModel& o = objectOf(model, p.uid, "rescuePoorPlacements");
    if (!model.isStatic(o) && !o.geometry.empty()) boxes.push_back({p.uid, boxOf(o, p.pose)});
  }
  // Every object of the model: those of the previous arrangement, and those gone from it (left out or
  // vanished at an earlier step) that the scan shows again somewhere.
  std::vector<std::int32_t> uids;
  for (const ObjectModel& o : model.objects) uids.push_back(o.uid);
  for (const Placement& p : previous.placements) uids.push_back(p.uid);
  std::sort(uids.begin(), uids.end());
  uids.erase(std::unique(uids.begin(), uids.end()), uids.end());
  for (const std::int32_t uid : uids) {
    const ObjectModel& obj = objectOf(model, uid, "rescuePoorPlacements");
    if (model.isStatic(obj) || obj.geometry.empty()) continue;
    const ObjectProposals* op = proposals.find(uid);
    if (!op) continue;
    const Placement* now = res.arrangement.find(uid);
    const double chosen_score = now ? now->score : 0.0;
    if (now && chosen_score >= params.poor_score) continue;
    for (const PoseCandidate& pc : op->candidates) {  // best first
      if (pc.score <= params.min_score || pc.score < chosen_score + params.min_gain) break;
      if (pc.from_history) continue;
      const Aabb b = boxOf(obj, pc.pose);
      bool occupied = false;
      for (const auto& ob : boxes) occupied = occupied || (ob.first != uid && boxOverlap(b, ob.second) > params.max_overlap);
      if (occupied) continue;
      if (appearance && params.max_colour_off < 3.0) {  // RGB in [0, 1]: no distance reaches sqrt(3)
        if (const std::optional<double> off = appearance->off(obj, pc.pose); off && *off > params.max_colour_off) {
          log::debug("rescuePoorPlacements: uid ", uid, " not to a proposal scoring ", pc.score, ": another colour there (", *off, " off)");
          continue;
        }
      }
      bool boxed = false;
      for (auto& ob : boxes)
        if (ob.first == uid) {
          ob.second = b;
          boxed = true;
        }
      if (!boxed) boxes.push_back({uid, b});
      res.rescued.push_back({uid, pc.pose, pc.score, chosen_score, now != nullptr});
      log::debug("rescuePoorPlacements: uid ", uid, " from score ", chosen_score, " to ", pc.score);
      place(res.arrangement, uid, pc.pose, pc.score);
      break;
    }
  }
  return res;
}

}  // namespace rescan::arrange
