#include "engine/propose/proposal_json.h"

#include <nlohmann/json.hpp>

#include <numbers>

namespace rescan::propose {

std::string proposalJson(const ProposeResult& r, const ClassTable& classes) {
  nlohmann::ordered_json j;
  j["format"] = "rescan-proposals";
  j["version"] = 1;
  j["device"] = r.device;
  j["seconds"] = r.seconds;
  j["field_seconds"] = r.field_seconds;
  j["poses_scored"] = r.poses_scored;
  j["point_pose_evaluations"] = r.point_pose_evaluations;
  j["objects"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < r.proposals.objects.size(); ++i) {
    const ObjectProposals& o = r.proposals.objects[i];
    nlohmann::ordered_json jo;
    jo["uid"] = o.uid;
    jo["class"] = o.class_id;
    jo["class_name"] = classes.name(o.class_id);
    if (i < r.objects.size()) jo["seconds"] = r.objects[i].seconds;
    jo["candidates"] = nlohmann::ordered_json::array();
    for (const PoseCandidate& c : o.candidates) {
      nlohmann::ordered_json jc;
      const Mat4d m = c.pose.matrix();
      std::vector<double> flat;
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < 4; ++b) flat.push_back(m(a, b));
      jc["pose"] = flat;
      jc["x"] = c.pose.t.x();
      jc["z"] = c.pose.t.z();
      jc["yaw_deg"] = c.pose.yaw() * 180.0 / std::numbers::pi;
      jc["score"] = c.score;
      jc["from_history"] = c.from_history;
      jo["candidates"].push_back(jc);
    }
    jo["stages"] = nlohmann::ordered_json::array();
    if (i < r.objects.size())
      for (const StageStats& s : r.objects[i].stages)
        jo["stages"].push_back({{"stage", s.stage}, {"poses_in", s.poses_in}, {"poses_out", s.poses_out},
                                {"points", s.points}, {"seconds", s.seconds}});
    j["objects"].push_back(jo);
  }
  return j.dump(2) + "\n";
}

}  // namespace rescan::propose
