// Step-to-step changes by rejection sampling over the layout rules.
#include "engine/synth/motion.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

namespace rescan::synth {
namespace {

constexpr double kRadToDeg = 57.29577951308232;

// Unannotated clutter (class 0) is never picked: it only rides along on what it rests on.
bool movable(const Template& t) { return !t.is_static && !isRoomStructure(t) && t.class_id != 0; }

// Everything resting on `instance`, directly or on something that rests on it.
std::vector<std::int32_t> carriedBy(const std::vector<ObjectState>& objects, std::int32_t instance) {
  std::vector<std::int32_t> out;
  std::vector<std::int32_t> todo{instance};
  while (!todo.empty()) {
    const std::int32_t c = todo.back();
    todo.pop_back();
    for (const auto& o : objects)
      if (o.carrier == c) {
        out.push_back(o.instance);
        todo.push_back(o.instance);
      }
  }
  return out;
}

ObjectState* findIn(std::vector<ObjectState>& objects, std::int32_t instance) {
  for (auto& o : objects)
    if (o.instance == instance) return &o;
  return nullptr;
}

Change describe(std::int32_t instance, ChangeType type, std::int32_t other, const Pose& from, const Pose& to) {
  return {instance, type, other, from.floorDistanceTo(to), from.rotationAngleTo(to) * kRadToDeg};
}

class Mover {
 public:
  Mover(Step& s, std::vector<Template>& templates, const Room& room, std::span<const ObjectBox> keep_out, const MotionParams& p, Rng& rng)
      : s_(s), t_(templates), room_(room), keep_out_(keep_out), p_(p), rng_(rng) {}

  const Template& tmpl(const ObjectState& o) const { return t_[static_cast<std::size_t>(o.template_index)]; }
  bool touched(std::int32_t i) const { return std::find(touched_.begin(), touched_.end(), i) != touched_.end(); }

  // Objects that may be picked for a change: movable, untouched; `free_only`: not resting on anything.
  std::vector<std::int32_t> candidates(bool free_only) const {
    std::vector<std::int32_t> out;
    for (const auto& o : s_.objects)
      if (movable(tmpl(o)) && !touched(o.instance) && (!free_only || o.carrier == kNoInstance)) out.push_back(o.instance);
    return out;
  }

  void remove(std::int32_t instance) {
    std::vector<std::int32_t> gone = carriedBy(s_.objects, instance);
    gone.insert(gone.begin(), instance);
    for (std::int32_t g : gone) {
      s_.changes.push_back({g, ChangeType::kRemoved, kNoInstance, 0.0, 0.0});
      touched_.push_back(g);
    }
    std::erase_if(s_.objects, [&](const ObjectState& o) { return std::find(gone.begin(), gone.end(), o.instance) != gone.end(); });
  }

  // Would `instance` (and what it carries) fit at `pose`, ignoring itself, its load and `also_ignore`?
  bool fitsAt(std::int32_t instance, const Pose& pose, std::span<const std::int32_t> also_ignore) const {
    const ObjectState& o = *s_.find(instance);
    std::vector<std::int32_t> ignore = carriedBy(s_.objects, instance);
    ignore.push_back(instance);
    ignore.insert(ignore.end(), also_ignore.begin(), also_ignore.end());
    if (!poseFits(t_, s_.objects, room_, keep_out_, o.template_index, pose, ignore, kNoInstance, p_.margin)) return false;
    const Pose delta = pose * o.pose.inverse();
    for (std::int32_t c : carriedBy(s_.objects, instance)) {
      const ObjectState& co = *s_.find(c);
      if (!poseFits(t_, s_.objects, room_, keep_out_, co.template_index, delta * co.pose, ignore, kNoInstance, p_.margin)) return false;
    }
    return true;
  }

  // Sets the pose of `instance`, carries its load along and records the changes.
  void place(std::int32_t instance, const Pose& pose, ChangeType type, std::int32_t other) {
    ObjectState& o = *find(instance);
    const Pose delta = pose * o.pose.inverse();
    s_.changes.push_back(describe(instance, type, other, o.pose, pose));
    touched_.push_back(instance);
    const std::vector<std::int32_t> load = carriedBy(s_.objects, instance);
    o.pose = pose;
    for (std::int32_t c : load) {
      ObjectState& co = *find(c);
      const Pose np = delta * co.pose;
      s_.changes.push_back(describe(c, ChangeType::kCarried, co.carrier, co.pose, np));
      touched_.push_back(c);
      co.pose = np;
    }
  }

  ObjectState* find(std::int32_t instance) { return findIn(s_.objects, instance); }

  Pose randomFloorPose() {
    const double x = rng_.uniform(-0.5 * room_.width + 0.2, 0.5 * room_.width - 0.2);
    const double z = rng_.uniform(-0.5 * room_.depth + 0.2, 0.5 * room_.depth - 0.2);
    return Pose::floor(x, z, rng_.uniform(-3.141592653589793, 3.141592653589793));
  }

  bool tryMove(std::int32_t instance) {
    const Pose from = find(instance)->pose;
    for (int a = 0; a < p_.attempts; ++a) {
      Pose to = randomFloorPose();
      to.t.y() = from.t.y();
      const double d = from.floorDistanceTo(to);
      if (d < p_.min_distance || d > p_.max_distance) continue;
      if (!fitsAt(instance, to, {})) continue;
      place(instance, to, ChangeType::kMoved, kNoInstance);
      return true;
    }
    return false;
  }

  bool trySwap(std::int32_t a, std::int32_t b) {
    const Pose pa = find(a)->pose, pb = find(b)->pose;
    const std::int32_t both[2] = {a, b};
    std::vector<std::int32_t> ignore = carriedBy(s_.objects, a), lb = carriedBy(s_.objects, b);
    ignore.insert(ignore.end(), lb.begin(), lb.end());
    ignore.insert(ignore.end(), both, both + 2);
    if (!fitsAt(a, pb, ignore) || !fitsAt(b, pa, ignore)) return false;
    place(a, pb, ChangeType::kSwapped, b);
    place(b, pa, ChangeType::kSwapped, a);
    return true;
  }

  void touch(std::int32_t i) { touched_.push_back(i); }

 private:
  Step& s_;
  std::vector<Template>& t_;
  const Room& room_;
  std::span<const ObjectBox> keep_out_;
  const MotionParams& p_;
  Rng& rng_;
  std::vector<std::int32_t> touched_;
};

template <typename T>
const T& pickOne(const std::vector<T>& v, Rng& rng) { return v[rng.index(v.size())]; }

}  // namespace

const char* changeName(ChangeType type) {
  switch (type) {
    case ChangeType::kMoved: return "moved";
    case ChangeType::kSwapped: return "swapped";
    case ChangeType::kCarried: return "carried";
    case ChangeType::kRemoved: return "removed";
    case ChangeType::kNew: return "new";
  }
  return "?";
}

const ObjectState* Step::find(std::int32_t instance) const {
  for (const auto& o : objects)
    if (o.instance == instance) return &o;
  return nullptr;
}

Step advanceStep(const Step& prev, const Step& first, std::vector<Template>& templates, const Room& room,
                 std::span<const ObjectBox> keep_out, const MotionParams& p, Rng& rng, std::int32_t& next_instance) {
  Step s;
  s.objects = prev.objects;
  Mover m(s, templates, room, keep_out, p, rng);

  // Removals first: they free floor space for the moves.
  for (int i = p.removals.draw(rng); i > 0; --i) {
    auto c = m.candidates(false);
    if (p.remove_unloaded) std::erase_if(c, [&](std::int32_t x) { return !carriedBy(s.objects, x).empty(); });
    if (c.empty()) break;
    m.remove(pickOne(c, rng));
  }

  // Swaps of identical objects (same template), each with what rests on it.
  for (int i = p.swaps.draw(rng); i > 0; --i) {
    std::map<int, std::vector<std::int32_t>> by_template;  // by template, or by kind for swap_similar
    for (std::int32_t c : m.candidates(true)) {
      const int t = m.find(c)->template_index;
      by_template[p.swap_similar ? static_cast<int>(templates[static_cast<std::size_t>(t)].kind) : t].push_back(c);
    }
    std::vector<std::vector<std::int32_t>> groups;
    for (auto& [t, g] : by_template)
      if (g.size() >= 2) groups.push_back(g);
    bool done = false;
    for (int a = 0; a < 20 && !done && !groups.empty(); ++a) {
      const auto& g = pickOne(groups, rng);
      const std::size_t x = rng.index(g.size()), y = (x + 1 + rng.index(g.size() - 1)) % g.size();
      done = m.trySwap(g[x], g[y]);
    }
  }

  for (int i = p.moves.draw(rng); i > 0; --i) {
    auto c = m.candidates(true);
    if (c.empty()) break;
    std::vector<std::int32_t> carriers;
    for (std::int32_t x : c)
      if (!carriedBy(s.objects, x).empty()) carriers.push_back(x);
    const bool prefer = !carriers.empty() && rng.uniform() < p.carrier_move_probability;
    for (int a = 0; a < 10; ++a) {
      const std::int32_t pick = prefer && a < 5 ? pickOne(carriers, rng) : pickOne(c, rng);
      if (m.tryMove(pick)) break;
      m.touch(pick);  // does not fit anywhere reachable: leave it
      c = m.candidates(true);
      if (c.empty()) break;
    }
  }

  for (int i = p.additions.draw(rng); i > 0; --i) {
    std::vector<int> copyable;
    for (std::size_t t = 0; t < templates.size(); ++t) {
      const Template& tt = templates[t];
      if (movable(tt) && tt.kind != Kind::kTableLamp && tt.kind != Kind::kBooks && tt.kind != Kind::kBed && tt.kind != Kind::kSofa &&
          !isPropKind(tt.kind))
        copyable.push_back(static_cast<int>(t));
    }
    int ti = -1;
    bool created = false;
    if (!copyable.empty() && rng.uniform() < p.copy_probability) {
      ti = pickOne(copyable, rng);
    } else {
      static constexpr Kind kNew[] = {Kind::kBox, Kind::kOtherFurniture, Kind::kChairFourLeg, Kind::kChairSpindle, Kind::kFloorLamp, Kind::kBox};
      const Kind k = kNew[rng.index(std::size(kNew))];
      int n = 0;
      for (const auto& tt : templates) n += tt.kind == k && !isRoomStructure(tt);
      templates.push_back(makeTemplate(k, rng, std::string(kindName(k)) + ".new" + std::to_string(next_instance) + "." + std::to_string(n)));
      ti = static_cast<int>(templates.size()) - 1;
      created = true;
    }
    bool placed = false;
    for (int a = 0; a < p.attempts && !placed; ++a) {
      const Pose pose = m.randomFloorPose();
      if (!poseFits(templates, s.objects, room, keep_out, ti, pose, {}, kNoInstance, p.margin)) continue;
      const std::int32_t id = next_instance++;
      s.objects.push_back({id, ti, pose, kNoInstance});
      s.changes.push_back({id, ChangeType::kNew, kNoInstance, 0.0, 0.0});
      m.touch(id);
      placed = true;
    }
    if (!placed && created) templates.pop_back();
  }

  s.changed_since_0 = changedSince(first, s);
  std::erase_if(s.changed_since_0, [&](std::int32_t id) {
    return templates[static_cast<std::size_t>(s.find(id)->template_index)].class_id == 0;
  });
  return s;
}

std::vector<std::int32_t> changedSince(const Step& first, const Step& step, double min_distance, double min_angle_deg) {
  std::vector<std::int32_t> out;
  for (const auto& o : step.objects) {
    const ObjectState* f0 = first.find(o.instance);
    if (!f0) continue;
    if (f0->pose.distanceTo(o.pose) > min_distance || f0->pose.rotationAngleTo(o.pose) * kRadToDeg > min_angle_deg) out.push_back(o.instance);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace rescan::synth
