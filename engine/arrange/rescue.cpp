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
  if (!(params.displace_gain >= 0.0)) bad("displace_gain must be >= 0");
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
  // Whether the scan at `pose` shows another colour than the object's own (never without colour evidence).
  const auto offColour = [&](const ObjectModel& obj, const Pose& pose) {
    if (!appearance || params.max_colour_off >= 3.0) return false;  // RGB in [0, 1]: no distance reaches sqrt(3)
    const std::optional<double> off = appearance->off(obj, pose);
    return off && *off > params.max_colour_off;
  };
  // A placed object's score, by uid (0 when left out).
  const auto scoreOf = [&](std::int32_t uid) {
    const Placement* p = res.arrangement.find(uid);
    return p ? p->score : 0.0;
  };
  // Whether the occupant `occ` (posed box `occ_box`) gives way to `obj`'s proposal scoring `score` (posed box
  // `box`): the scan hardly supports the occupant there, and the proposal fits far better (a hidden
  // object's model laid over another object). The more the scan shows of the occupant (its score s), the
  // more of its box the proposal's must cover (a share of at least s), so that a prop fitting on a table is
  // no evidence against the table. A poorly placed object does not displace one of its own class: which of
  // two of a kind stands where is the lookalike pass's question (least motion, colour), and the carry
  // pass's for things on a moved support.
  const auto givesWay = [&](const ObjectModel& obj, bool poor, double score, const Aabb& box, std::int32_t occ, const Aabb& occ_box) {
    const double s = scoreOf(occ);
    return s < params.poor_score && score >= s + params.min_gain && boxCover(box, occ_box) >= s &&
           !(poor && objectOf(model, occ, "rescuePoorPlacements").class_id == obj.class_id);
  };
  // Looks at one object; `may_displace`: it may take a place whose occupants all give way (appended to
  // res.displaced).
  const auto lookAt = [&](std::int32_t uid, bool may_displace) {
    const ObjectModel& obj = objectOf(model, uid, "rescuePoorPlacements");
    if (model.isStatic(obj) || obj.geometry.empty()) return;
    const ObjectProposals* op = proposals.find(uid);
    if (!op) return;
    const Placement* now = res.arrangement.find(uid);
    const double chosen_score = now ? now->score : 0.0;
    // Candidates come best first, and none is taken unless it beats min_score and the placement: when the
    // best does not, nothing below needs asking (the colour test costs a scan lookup per placement).
    if (op->candidates.empty() || op->candidates.front().score <= std::max(params.min_score, chosen_score)) return;
    const bool poor = !now || chosen_score < params.poor_score;
    // A placement showing another object's colour is taken for another object: any better proposal showing
    // the object's own colour replaces it.
    const bool off_colour = !poor && offColour(obj, now->pose);
    // A placement that fits and shows the object's colour was the arrangement's choice between free places:
    // the object leaves it only for a place that a poorly placed object holds.
    const bool only_displacing = !poor && !off_colour;
    if (only_displacing && !may_displace) return;
    const double gain = poor ? params.min_gain : off_colour ? 0.0 : params.displace_gain;
    for (const PoseCandidate& pc : op->candidates) {  // best first
      if (pc.score <= params.min_score || pc.score < chosen_score + gain || pc.score <= chosen_score) break;
      if (pc.from_history) continue;
      const Aabb b = boxOf(obj, pc.pose);
      std::vector<std::int32_t> occupants;
      bool blocked = false;
      for (const auto& ob : boxes)
        if (ob.first != uid && boxOverlap(b, ob.second) > params.max_overlap) {
          blocked = blocked || !may_displace || !givesWay(obj, poor, pc.score, b, ob.first, ob.second);
          occupants.push_back(ob.first);
        }
      if (blocked || (only_displacing && occupants.empty())) continue;
      if (offColour(obj, pc.pose)) {
        log::debug("rescuePoorPlacements: uid ", uid, " not to a proposal scoring ", pc.score, ": another colour there");
        continue;
      }
      for (const std::int32_t o : occupants) {
        log::debug("rescuePoorPlacements: uid ", o, " (score ", scoreOf(o), ") gives way to uid ", uid);
        std::erase_if(res.arrangement.placements, [&](const Placement& p) { return p.uid == o; });
        std::erase_if(boxes, [&](const auto& ob) { return ob.first == o; });
        res.displaced.push_back(o);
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
  };
  // Objects in uid order; then those displaced, each looked at once more as left out (without displacing
  // in turn, so that no two objects take a place from each other in a cycle).
  for (const std::int32_t uid : uids) lookAt(uid, params.displace_gain <= 1.0);
  std::vector<std::int32_t> displaced = res.displaced;
  std::sort(displaced.begin(), displaced.end());
  displaced.erase(std::unique(displaced.begin(), displaced.end()), displaced.end());
  for (const std::int32_t uid : displaced)
    if (!res.arrangement.find(uid)) lookAt(uid, false);
  return res;
}

}  // namespace rescan::arrange
