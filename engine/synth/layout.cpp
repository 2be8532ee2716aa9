// Step-0 layout: room structure, then furniture groups placed by rejection sampling.
#include "engine/synth/layout.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <string>

namespace rescan::synth {
namespace {

constexpr float kPi = 3.14159265358979f;

float wallYaw(int wall) {
  constexpr float yaw[4] = {0.f, -kPi / 2, kPi, kPi / 2};  // turns +Z (the template's front) into the room
  return yaw[wall & 3];
}
Vec3f wallOrigin(const Room& r, int wall) {
  switch (wall & 3) {
    case 0: return {0.f, 0.f, -0.5f * r.depth};
    case 1: return {0.5f * r.width, 0.f, 0.f};
    case 2: return {0.f, 0.f, 0.5f * r.depth};
    default: return {-0.5f * r.width, 0.f, 0.f};
  }
}

float f(Rng& rng, float lo, float hi) { return static_cast<float>(rng.uniform(lo, hi)); }

// Places groups of templates: every member is tested against what is already placed (and the group's
// earlier members) and the group is kept only when its required members all fit.
class Placer {
 public:
  struct Member {
    int tmpl = 0;
    Pose pose;
    int carrier = -1;       // index of the member it rests on, or -1
    bool optional = false;  // skipped (with what rests on it) when it does not fit
  };

  Placer(Layout& layout, Rng& rng, const RoomParams& p) : l_(layout), rng_(rng), p_(p) {}

  // The first template of `kind` when `reuse` and one exists, else a new one.
  int templateFor(Kind kind, bool reuse) {
    if (reuse)
      for (std::size_t i = 0; i < l_.templates.size(); ++i)
        if (l_.templates[i].kind == kind && !isRoomStructure(l_.templates[i])) return static_cast<int>(i);
    const int n = counts_[kind]++;
    l_.templates.push_back(makeTemplate(kind, rng_, std::string(kindName(kind)) + "." + std::to_string(n)));
    return static_cast<int>(l_.templates.size()) - 1;
  }
  const Template& tmpl(int i) const { return l_.templates[static_cast<std::size_t>(i)]; }

  bool tryAdd(const std::vector<Member>& group) {
    const std::size_t start = l_.objects.size();
    std::vector<std::int32_t> id(group.size(), kNoInstance);
    std::int32_t next = l_.next_instance;
    for (std::size_t i = 0; i < group.size(); ++i) {
      const Member& m = group[i];
      const std::int32_t carrier = m.carrier >= 0 ? id[static_cast<std::size_t>(m.carrier)] : kNoInstance;
      const bool carrier_missing = m.carrier >= 0 && carrier == kNoInstance;
      if (carrier_missing || !poseFits(l_.templates, l_.objects, l_.room, l_.keep_out, m.tmpl, m.pose, {}, carrier, p_.margin)) {
        if (m.optional) continue;
        l_.objects.resize(start);
        return false;
      }
      id[i] = next++;
      l_.objects.push_back({id[i], m.tmpl, m.pose, carrier});
    }
    l_.next_instance = next;
    return true;
  }

  // One object resting on the existing instance `carrier` (or on the floor for kNoInstance), when it fits.
  bool tryAddOne(int tmpl, const Pose& pose, std::int32_t carrier) {
    if (!poseFits(l_.templates, l_.objects, l_.room, l_.keep_out, tmpl, pose, {}, carrier, p_.margin)) return false;
    l_.objects.push_back({l_.next_instance++, tmpl, pose, carrier});
    return true;
  }

  // Repeats `make` (which draws a new candidate group) until one fits or attempts run out.
  template <typename Make>
  bool place(Make make) {
    for (int a = 0; a < p_.attempts; ++a)
      if (tryAdd(make())) return true;
    return false;
  }

  // A uniformly random position in the room (poseFits then checks the object's bounds).
  Pose freePose(float yaw) {
    const float x = f(rng_, -0.5f * l_.room.width + 0.2f, 0.5f * l_.room.width - 0.2f);
    const float z = f(rng_, -0.5f * l_.room.depth + 0.2f, 0.5f * l_.room.depth - 0.2f);
    return Pose::floor(x, z, yaw);
  }
  int randomWall() { return static_cast<int>(rng_.index(4)); }
  float randomAlong(int wall, float half_width) {
    const float lim = std::max(0.f, 0.5f * wallLength(l_.room, wall) - half_width - 0.02f);
    return f(rng_, -lim, lim);
  }
  // Pose on top of `carrier_pose`'s support surface, at (x, z) in the carrier frame.
  static Pose onTop(const Template& carrier, const Pose& carrier_pose, float x, float z, float yaw) {
    return carrier_pose * Pose::floor(x, z, yaw, carrier.support_height);
  }
  // A random spot on the carrier's top for an object of half-size `half` (x, z) when it fits there.
  Pose randomOnTop(int carrier, const Pose& carrier_pose, int item) {
    const Template& c = tmpl(carrier);
    const Template& t = tmpl(item);
    const float yaw = f(rng_, -kPi, kPi);
    const float rad = 0.5f * Eigen::Vector2f(t.bounds.size().x(), t.bounds.size().z()).norm();
    const float hx = std::max(0.f, c.support_half.x() - rad), hz = std::max(0.f, c.support_half.y() - rad);
    return onTop(c, carrier_pose, f(rng_, -hx, hx), f(rng_, -hz, hz), yaw);
  }

  // A random spot for `item` on the surface of `carrier` at height `level` (object frame of the carrier).
  Pose randomOnLevel(int carrier, const Pose& carrier_pose, int item, float level) {
    const Template& c = tmpl(carrier);
    const Template& t = tmpl(item);
    const float yaw = f(rng_, -kPi, kPi);
    const float rad = 0.5f * Eigen::Vector2f(t.bounds.size().x(), t.bounds.size().z()).norm();
    const float hx = std::max(0.f, c.support_half.x() - rad), hz = std::max(0.f, c.support_half.y() - rad);
    return carrier_pose * Pose::floor(c.support_center.x() + f(rng_, -hx, hx), c.support_center.y() + f(rng_, -hz, hz), yaw, level);
  }

  Rng& rng() { return rng_; }
  Layout& layout() { return l_; }
  const Layout& layoutConst() const { return l_; }

 private:
  Layout& l_;
  Rng& rng_;
  const RoomParams& p_;
  std::map<Kind, int> counts_;
};

Rgb jittered(Rgb c, Rng& rng, int amount) {
  const int s = static_cast<int>(rng.uniform(-amount, amount));
  return {static_cast<std::uint8_t>(std::clamp(c[0] + s, 0, 255)), static_cast<std::uint8_t>(std::clamp(c[1] + s, 0, 255)),
          static_cast<std::uint8_t>(std::clamp(c[2] + s, 0, 255))};
}

void addStructure(Placer& pl, const RoomParams& p) {
  Layout& l = pl.layout();
  Rng& rng = pl.rng();
  const Room& r = l.room;
  static constexpr std::array<Rgb, 5> kWalls{{{228, 225, 218}, {240, 238, 232}, {215, 220, 225}, {225, 215, 195}, {200, 210, 200}}};
  static constexpr std::array<Rgb, 5> kFloors{{{176, 140, 100}, {150, 115, 80}, {160, 160, 158}, {120, 110, 100}, {200, 190, 170}}};
  const Rgb wall_color = jittered(kWalls[rng.index(kWalls.size())], rng, 6);
  const Rgb floor_color = jittered(kFloors[rng.index(kFloors.size())], rng, 6);
  const float t = r.wall_thickness;
  for (int w = 0; w < 4; ++w) {
    // walls 0 and 2 run past the corners so the room is closed
    const float len = wallLength(r, w) + ((w % 2 == 0) ? 2 * t : 0.f);
    l.templates.push_back(makeWall(len, r.height, t, wall_color, "wall." + std::to_string(w)));
    const int ti = static_cast<int>(l.templates.size()) - 1;
    l.objects.push_back({l.next_instance++, ti, Pose::floor(wallOrigin(r, w).x(), wallOrigin(r, w).z(), wallYaw(w)), kNoInstance});
  }
  l.templates.push_back(makeFloor(0.5f * r.width + t, 0.5f * r.depth + t, 0.05f, floor_color, "floor.0"));
  l.objects.push_back({l.next_instance++, static_cast<int>(l.templates.size()) - 1, Pose::identity(), kNoInstance});
  if (p.l_shape_probability > 0.f && rng.uniform() < p.l_shape_probability) {
    // a corner of the rectangle filled with solid wall: the room is L-shaped; furniture, doors and the
    // camera stay out of it (it is an obstacle like any object)
    const float bx = 0.5f * r.width * f(rng, p.l_shape_min, p.l_shape_max), bz = 0.5f * r.depth * f(rng, p.l_shape_min, p.l_shape_max);
    const float sx = rng.uniform() < 0.5 ? -1.f : 1.f, sz = rng.uniform() < 0.5 ? -1.f : 1.f;
    l.templates.push_back(makeWallBlock(bx + 0.5f * t, bz + 0.5f * t, r.height, wall_color, "wall.block"));
    const float cx = sx * (0.5f * r.width + 0.5f * t - bx), cz = sz * (0.5f * r.depth + 0.5f * t - bz);
    l.objects.push_back({l.next_instance++, static_cast<int>(l.templates.size()) - 1, Pose::floor(cx, cz, 0.f), kNoInstance});
  }

  // Doors, each with a swing area in front of it that stays free of furniture.
  const int doors = p.doors.draw(rng);
  for (int d = 0; d < doors; ++d) {
    const int ti = pl.templateFor(Kind::kDoor, false);
    const Template& dt = pl.tmpl(ti);
    pl.place([&] {
      const int w = pl.randomWall();
      return std::vector<Placer::Member>{{ti, wallPose(r, w, dt, pl.randomAlong(w, 0.5f * dt.bounds.size().x()), 0.f), -1, false}};
    });
    const ObjectState& placed = l.objects.back();
    if (placed.template_index != ti) continue;  // did not fit anywhere
    ObjectBox swing = objectBox(dt, placed.pose);
    const Vec3f in = placed.pose.rotate(Vec3f::UnitZ());
    const float depth = 0.5f * (dt.bounds.size().x() + 0.2f);
    swing.center += Eigen::Vector2f(in.x(), in.z()) * (depth - swing.half.y());
    swing.half.y() = depth;
    swing.half.x() += 0.1f;
    swing.y0 = 0.f;
    l.keep_out.push_back(swing);
  }
  const int windows = p.windows.draw(rng);
  for (int i = 0; i < windows; ++i) {
    const int ti = pl.templateFor(Kind::kWindow, rng.uniform() < 0.7);  // windows of a room often match
    const Template& wt = pl.tmpl(ti);
    const float sill = std::min(f(rng, 0.8f, 1.0f), r.height - 0.2f - wt.bounds.max.y());
    if (sill < 0.6f) continue;  // too tall for this room
    pl.place([&] {
      const int w = pl.randomWall();
      return std::vector<Placer::Member>{{ti, wallPose(r, w, wt, pl.randomAlong(w, 0.5f * wt.bounds.size().x()), 0.f, sill), -1, true}};
    });
  }
}

void addBedSet(Placer& pl) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  const int bed = pl.templateFor(Kind::kBed, false);
  const int ns = pl.templateFor(Kind::kNightStand, false);
  const int lamp = pl.templateFor(Kind::kTableLamp, false);
  const int stands = rng.uniform() < 0.7 ? 2 : 1;
  pl.place([&] {
    const Template& bt = pl.tmpl(bed);
    const Template& nt = pl.tmpl(ns);
    const int w = pl.randomWall();
    const float along = pl.randomAlong(w, 0.5f * bt.bounds.size().x() + (stands == 2 ? nt.bounds.size().x() + 0.1f : 0.f));
    std::vector<Placer::Member> g{{bed, wallPose(r, w, bt, along, 0.01f), -1, false}};
    const float off = 0.5f * bt.bounds.size().x() + 0.05f + 0.5f * nt.bounds.size().x();
    const float side = rng.uniform() < 0.5 ? -1.f : 1.f;
    for (int s = 0; s < stands; ++s) {
      g.push_back({ns, wallPose(r, w, nt, along + (s == 0 ? side : -side) * off, 0.02f), -1, true});
      const int carrier = static_cast<int>(g.size()) - 1;
      if (rng.uniform() < 0.85) g.push_back({lamp, Placer::onTop(nt, g.back().pose, f(rng, -0.02f, 0.02f), f(rng, -0.02f, 0.02f), f(rng, -kPi, kPi)), carrier, true});
    }
    return g;
  });
}

void addDiningSet(Placer& pl, const RoomParams& p) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  const int table = pl.templateFor(Kind::kTable, false);
  const int chair = pl.templateFor(rng.uniform() < 0.5 ? Kind::kChairFourLeg : Kind::kChairSpindle, false);
  const int n = p.dining_chairs.draw(rng);
  const int extra = rng.uniform() < 0.5 ? pl.templateFor(rng.uniform() < 0.5 ? Kind::kBooks : Kind::kBox, false) : -1;
  pl.place([&] {
    const Template& tt = pl.tmpl(table);
    const Template& ct = pl.tmpl(chair);
    const float yaw = static_cast<float>(rng.index(4)) * kPi / 2 + static_cast<float>(rng.normal(0.0, 0.04));
    const Pose tp = Pose::floor(f(rng, -0.5f * r.width + 0.8f, 0.5f * r.width - 0.8f), f(rng, -0.5f * r.depth + 0.8f, 0.5f * r.depth - 0.8f), yaw);
    std::vector<Placer::Member> g{{table, tp, -1, false}};
    const float thx = tt.bounds.max.x(), thz = tt.bounds.max.z(), cd = 0.5f * ct.bounds.size().z();
    const int per_side = std::max(1, static_cast<int>(2 * thx / 0.6f));
    // slots: long sides first (alternating), then the two ends; chairs face the table
    std::vector<Pose> slots;
    for (int i = 0; i < per_side; ++i) {
      const float x = -thx + (2 * thx) * (i + 0.5f) / per_side;
      slots.push_back(Pose::floor(x, thz + 0.06f + cd, kPi));
      slots.push_back(Pose::floor(x, -thz - 0.06f - cd, 0.f));
    }
    slots.push_back(Pose::floor(thx + 0.06f + cd, 0.f, -kPi / 2));
    slots.push_back(Pose::floor(-thx - 0.06f - cd, 0.f, kPi / 2));
    for (int i = 0; i < n && i < static_cast<int>(slots.size()); ++i) {
      // pulled out a little and turned a little, as people leave them
      const Pose jitter = Pose::floor(0.f, -f(rng, 0.f, 0.15f), static_cast<float>(rng.normal(0.0, 0.12)));
      g.push_back({chair, tp * slots[static_cast<std::size_t>(i)] * jitter, -1, true});
    }
    if (extra >= 0) g.push_back({extra, pl.randomOnTop(table, tp, extra), 0, true});
    return g;
  });
}

void addLounge(Placer& pl) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  const int sofa = pl.templateFor(Kind::kSofa, false);
  const int table = pl.templateFor(Kind::kCoffeeTable, false);
  const int books = rng.uniform() < 0.6 ? pl.templateFor(Kind::kBooks, false) : -1;
  pl.place([&] {
    const Template& st = pl.tmpl(sofa);
    const Template& tt = pl.tmpl(table);
    const int w = pl.randomWall();
    const Pose sp = wallPose(r, w, st, pl.randomAlong(w, 0.5f * st.bounds.size().x()), f(rng, 0.02f, 0.1f));
    const Pose tp = sp * Pose::floor(f(rng, -0.1f, 0.1f), st.bounds.max.z() + f(rng, 0.35f, 0.45f) + tt.bounds.max.z(), static_cast<float>(rng.normal(0.0, 0.05)));
    std::vector<Placer::Member> g{{sofa, sp, -1, false}, {table, tp, -1, true}};
    if (books >= 0) g.push_back({books, pl.randomOnTop(table, tp, books), 1, true});
    return g;
  });
}

void addDeskSet(Placer& pl) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  const int desk = pl.templateFor(Kind::kDesk, true);          // an office's desks match
  const int chair = pl.templateFor(Kind::kChairOffice, true);
  std::vector<int> items;
  if (rng.uniform() < 0.7) items.push_back(pl.templateFor(Kind::kTableLamp, rng.uniform() < 0.5));
  if (rng.uniform() < 0.8) items.push_back(pl.templateFor(Kind::kBooks, false));
  if (rng.uniform() < 0.3) items.push_back(pl.templateFor(Kind::kBox, false));
  pl.place([&] {
    const Template& dt = pl.tmpl(desk);
    const Template& ct = pl.tmpl(chair);
    const int w = pl.randomWall();
    const Pose dp = wallPose(r, w, dt, pl.randomAlong(w, 0.5f * dt.bounds.size().x()), f(rng, 0.01f, 0.05f));
    const Pose cp = dp * Pose::floor(f(rng, -0.25f, 0.25f), dt.bounds.max.z() + f(rng, 0.06f, 0.3f) + 0.5f * ct.bounds.size().z(),
                                     kPi + static_cast<float>(rng.normal(0.0, 0.3)));
    std::vector<Placer::Member> g{{desk, dp, -1, false}, {chair, cp, -1, true}};
    for (int it : items) g.push_back({it, pl.randomOnTop(desk, dp, it), 0, true});
    return g;
  });
}

void addAgainstWall(Placer& pl, Kind kind) {
  const Room& r = pl.layout().room;
  const int t = pl.templateFor(kind, pl.rng().uniform() < 0.4);
  pl.place([&] {
    const Template& tt = pl.tmpl(t);
    const int w = pl.randomWall();
    return std::vector<Placer::Member>{{t, wallPose(r, w, tt, pl.randomAlong(w, 0.5f * tt.bounds.size().x()), 0.01f), -1, false}};
  });
}

void addLoose(Placer& pl, Kind kind, bool near_wall) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  const int t = pl.templateFor(kind, rng.uniform() < 0.5);  // boxes and stools often come in identical copies
  pl.place([&] {
    const Template& tt = pl.tmpl(t);
    if (near_wall) {
      const int w = pl.randomWall();
      const Pose p = wallPose(r, w, tt, pl.randomAlong(w, 0.5f * tt.bounds.size().x()), f(rng, 0.02f, 0.2f));
      return std::vector<Placer::Member>{{t, p * Pose::floor(0.f, 0.f, static_cast<float>(rng.normal(0.0, 0.2))), -1, false}};
    }
    return std::vector<Placer::Member>{{t, pl.freePose(f(rng, -kPi, kPi)), -1, false}};
  });
}

void addPictures(Placer& pl, int n) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  for (int i = 0; i < n; ++i) {
    const int t = pl.templateFor(Kind::kPicture, false);
    const float y = f(rng, 1.2f, 1.6f);
    if (y + pl.tmpl(t).bounds.max.y() > r.height - 0.1f) continue;
    pl.place([&] {
      const int w = pl.randomWall();
      return std::vector<Placer::Member>{{t, wallPose(r, w, pl.tmpl(t), pl.randomAlong(w, pl.tmpl(t).bounds.max.x()), 0.f, y), -1, true}};
    });
  }
}


// ---- The clutter of real rooms (cluttered presets) ----

void addFitting(Placer& pl, Kind kind) {
  const Room& r = pl.layout().room;
  const int t = pl.templateFor(kind, false);
  pl.place([&] {
    const Template& tt = pl.tmpl(t);
    const int w = pl.randomWall();
    return std::vector<Placer::Member>{{t, wallPose(r, w, tt, pl.randomAlong(w, 0.5f * tt.bounds.size().x()), 0.01f), -1, false}};
  });
}

void addOnWall(Placer& pl, Kind kind, float y0, float y1) {
  const Room& r = pl.layout().room;
  Rng& rng = pl.rng();
  const int t = pl.templateFor(kind, false);
  const float y = f(rng, y0, y1);
  if (y + pl.tmpl(t).bounds.max.y() > r.height - 0.1f) return;
  pl.place([&] {
    const int w = pl.randomWall();
    return std::vector<Placer::Member>{{t, wallPose(r, w, pl.tmpl(t), pl.randomAlong(w, pl.tmpl(t).bounds.max.x()), 0.01f, y), -1, false}};
  });
}

// Prop kinds that suit a support of `kind`.
std::vector<Kind> propsFor(Kind kind) {
  switch (kind) {
    case Kind::kDesk: return {Kind::kMonitor, Kind::kKeyboard, Kind::kCup, Kind::kBottle, Kind::kBooks, Kind::kPlant, Kind::kBox, Kind::kBag};
    case Kind::kTable:
    case Kind::kCoffeeTable: return {Kind::kCup, Kind::kBottle, Kind::kBooks, Kind::kPlant, Kind::kBag, Kind::kBox, Kind::kClothes};
    case Kind::kNightStand: return {Kind::kBooks, Kind::kCup, Kind::kBottle, Kind::kPlant};
    case Kind::kBed: return {Kind::kPillow, Kind::kClothes, Kind::kBag, Kind::kTowel, Kind::kBooks};
    case Kind::kSofa: return {Kind::kPillow, Kind::kPillow, Kind::kClothes, Kind::kBag};
    case Kind::kCounter: return {Kind::kBottle, Kind::kCup, Kind::kTowel, Kind::kPlant, Kind::kBox};
    case Kind::kCabinet: return {Kind::kPlant, Kind::kBooks, Kind::kBox, Kind::kBottle};
    case Kind::kShelves:
    case Kind::kBookshelf: return {Kind::kBooks, Kind::kBox, Kind::kBottle, Kind::kPlant, Kind::kCup, Kind::kTowel, Kind::kClothes, Kind::kBag};
    default: return {};
  }
}

// A prop template of `kind`: often one more copy of one already in the room.
int propTemplate(Placer& pl, Kind kind, float copy_probability) {
  return pl.templateFor(kind, pl.rng().uniform() < copy_probability);
}

// Annotated objects of the room so far: not walls, floor or unannotated clutter (as scanStatistics counts).
int annotatedObjects(const Placer& pl) {
  int n = 0;
  for (const ObjectState& o : pl.layoutConst().objects) {
    const std::int32_t c = pl.tmpl(o.template_index).class_id;
    n += c != 0 && c != 1 && c != 2;
  }
  return n;
}

// The box of a template seen from above and the sides, m²: about what a scan of it can show.
float shownArea(const Template& t) {
  const Vec3f s = t.bounds.size();
  return s.x() * s.z() + 2.f * (s.x() + s.z()) * s.y();
}

// Which prop kinds a room may use: those of classes it already has, and of new classes while there are
// fewer than class_budget (in a random order, so rooms differ in which).
std::vector<Kind> allowedPropKinds(Placer& pl, const RoomParams& p, std::vector<Kind> kinds) {
  if (p.class_budget <= 0) return kinds;
  std::set<std::int32_t> classes;
  for (const ObjectState& o : pl.layoutConst().objects)
    if (pl.tmpl(o.template_index).class_id > 0) classes.insert(pl.tmpl(o.template_index).class_id);
  Rng& rng = pl.rng();
  for (std::size_t i = kinds.size(); i > 1; --i) std::swap(kinds[i - 1], kinds[rng.index(i)]);
  std::vector<Kind> out;
  for (Kind k : kinds) {
    const std::int32_t c = classOf(k);
    if (classes.count(c) || static_cast<int>(classes.size()) < p.class_budget) {
      classes.insert(c);
      out.push_back(k);
    }
  }
  return out;
}

bool allowed(const std::vector<Kind>& kinds, Kind k) { return std::find(kinds.begin(), kinds.end(), k) != kinds.end(); }

void addProps(Placer& pl, const RoomParams& p) {
  Layout& l = pl.layout();
  Rng& rng = pl.rng();
  static constexpr Kind kAll[] = {Kind::kMonitor, Kind::kKeyboard, Kind::kCup,    Kind::kBottle, Kind::kBooks,  Kind::kPlant,
                                  Kind::kBox,     Kind::kBag,      Kind::kClothes, Kind::kPillow, Kind::kTowel, Kind::kBin};
  const std::vector<Kind> ok = allowedPropKinds(pl, p, std::vector<Kind>(std::begin(kAll), std::end(kAll)));
  const int target = p.objects.max > 0 ? p.objects.draw(rng) : 0;
  const int have = annotatedObjects(pl);
  const int small_cap = target > 0 ? static_cast<int>(std::lround(p.small_prop_share * std::max(0, target - have))) : 1 << 30;
  int small = 0;
  auto full = [&] { return target > 0 && annotatedObjects(pl) >= target; };
  // A prop template of one of `kinds` (allowed, and small only while the cap allows), or -1.
  auto pickProp = [&](const std::vector<Kind>& kinds) {
    for (int a = 0; a < 6; ++a) {
      const Kind k = kinds[rng.index(kinds.size())];
      if (!allowed(ok, k)) continue;
      const int t = propTemplate(pl, k, p.prop_copy_probability);
      if (shownArea(pl.tmpl(t)) < p.small_prop_area && small >= small_cap) continue;
      return t;
    }
    return -1;
  };

  // support levels: (carrier, height, clearance, kinds)
  struct Level {
    ObjectState carrier;
    float y, clearance;
    std::vector<Kind> kinds;
  };
  std::vector<Level> levels;
  const std::vector<ObjectState> furniture = l.objects;  // supports placed so far (props do not carry props)
  for (const ObjectState& o : furniture) {
    const Template& t = pl.tmpl(o.template_index);
    if (t.support_height <= 0.f || o.carrier != kNoInstance || t.class_id == 0) continue;
    const std::vector<Kind> kinds = propsFor(t.kind);
    if (kinds.empty()) continue;
    const float top_clearance = t.kind == Kind::kBookshelf ? 0.f : l.room.height - 0.3f - static_cast<float>(o.pose.t.y()) - t.support_height;
    for (float y : t.shelf_levels) levels.push_back({o, y, t.shelf_clearance, kinds});
    levels.push_back({o, t.support_height, std::min(0.6f, top_clearance), kinds});
  }

  static constexpr Kind kFloor[] = {Kind::kBag, Kind::kBin, Kind::kPlant, Kind::kBox, Kind::kBin, Kind::kBag};
  const std::vector<Kind> floor_kinds(std::begin(kFloor), std::end(kFloor));
  auto floorProp = [&] {
    const int t = pickProp(floor_kinds);
    if (t < 0) return;
    const bool near_wall = rng.uniform() < 0.7;
    if (pl.place([&] {
          const Template& tt = pl.tmpl(t);
          if (near_wall) {
            const int w = pl.randomWall();
            return std::vector<Placer::Member>{{t, wallPose(l.room, w, tt, pl.randomAlong(w, 0.5f * tt.bounds.size().x()), f(rng, 0.02f, 0.15f)), -1, false}};
          }
          return std::vector<Placer::Member>{{t, pl.freePose(f(rng, -kPi, kPi)), -1, false}};
        }) &&
        shownArea(pl.tmpl(t)) < p.small_prop_area)
      ++small;
  };
  // One prop on `lv`, tried at a few spots; whether it was placed.
  auto levelProp = [&](const Level& lv) {
    const int t = pickProp(lv.kinds);
    if (t < 0 || pl.tmpl(t).bounds.max.y() > lv.clearance) return false;
    for (int a = 0; a < 25; ++a)
      if (pl.tryAddOne(t, pl.randomOnLevel(lv.carrier.template_index, lv.carrier.pose, t, lv.y), lv.carrier.instance)) {
        small += shownArea(pl.tmpl(t)) < p.small_prop_area;
        return true;
      }
    return false;
  };

  if (target <= 0) {  // a drawn number of props on every level and the floor
    for (int i = p.floor_props.draw(rng); i > 0; --i) floorProp();
    for (const Level& lv : levels)
      for (int i = p.props_per_support.draw(rng); i > 0; --i) levelProp(lv);
    return;
  }
  for (int i = p.floor_props.draw(rng); i > 0 && !full(); --i) floorProp();
  for (int round = 0; round < p.props_per_support.max && !full(); ++round)
    for (const Level& lv : levels) {
      if (full()) break;
      levelProp(lv);
    }
  // then the floor, until the count is reached or the tries run out (a crowded room ends short)
  for (int a = 0; a < 40 && !full(); ++a) floorProp();
}

// Unannotated things: on a random support (carried: they move and vanish with it) or on the floor.
void addClutter(Placer& pl, const RoomParams& p) {
  Layout& l = pl.layout();
  Rng& rng = pl.rng();
  for (int i = p.clutter.draw(rng); i > 0; --i) {
    const int t = pl.templateFor(Kind::kClutter, false);
    std::vector<ObjectState> supports;
    for (const ObjectState& o : l.objects)
      if (pl.tmpl(o.template_index).support_height > 0.f && o.carrier == kNoInstance && pl.tmpl(o.template_index).kind != Kind::kBookshelf)
        supports.push_back(o);
    if (!supports.empty() && rng.uniform() < p.clutter_on_support) {
      const ObjectState s = supports[rng.index(supports.size())];
      for (int a = 0; a < 20; ++a)
        if (pl.tryAddOne(t, pl.randomOnLevel(s.template_index, s.pose, t, pl.tmpl(s.template_index).support_height), s.instance)) break;
      continue;
    }
    const bool near_wall = rng.uniform() < 0.5;
    pl.place([&] {
      const Template& tt = pl.tmpl(t);
      if (!near_wall) return std::vector<Placer::Member>{{t, pl.freePose(f(rng, -kPi, kPi)), -1, false}};
      const int w = pl.randomWall();
      return std::vector<Placer::Member>{{t, wallPose(l.room, w, tt, pl.randomAlong(w, 0.5f * tt.bounds.size().x()), f(rng, 0.01f, 0.3f)), -1, false}};
    });
  }
}

}  // namespace

ObjectBox objectBox(const Template& t, const Pose& pose) {
  ObjectBox b;
  const Vec3f c = pose.apply(Vec3f(t.bounds.center().x(), 0.f, t.bounds.center().z()));
  const Vec3f ax = pose.rotate(Vec3f::UnitX());
  b.center = {c.x(), c.z()};
  b.axis_x = Eigen::Vector2f(ax.x(), ax.z()).normalized();
  b.half = {0.5f * t.bounds.size().x(), 0.5f * t.bounds.size().z()};
  b.y0 = static_cast<float>(pose.t.y()) + t.bounds.min.y();
  b.y1 = static_cast<float>(pose.t.y()) + t.bounds.max.y();
  return b;
}

bool boxesOverlap(const ObjectBox& a, const ObjectBox& b, float margin) {
  constexpr float kHeightSlack = 0.001f;
  if (a.y0 >= b.y1 - kHeightSlack || b.y0 >= a.y1 - kHeightSlack) return false;
  const Eigen::Vector2f az(-a.axis_x.y(), a.axis_x.x()), bz(-b.axis_x.y(), b.axis_x.x());
  const Eigen::Vector2f d = b.center - a.center;
  for (const Eigen::Vector2f& axis : {a.axis_x, az, b.axis_x, bz}) {
    const float ra = a.half.x() * std::abs(a.axis_x.dot(axis)) + a.half.y() * std::abs(az.dot(axis));
    const float rb = b.half.x() * std::abs(b.axis_x.dot(axis)) + b.half.y() * std::abs(bz.dot(axis));
    if (std::abs(d.dot(axis)) >= ra + rb + margin) return false;
  }
  return true;
}

bool insideRoom(const ObjectBox& box, const Room& room, float margin) {
  const Eigen::Vector2f az(-box.axis_x.y(), box.axis_x.x());
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector2f c = box.center + ((i & 1) ? 1.f : -1.f) * box.half.x() * box.axis_x + ((i & 2) ? 1.f : -1.f) * box.half.y() * az;
    if (std::abs(c.x()) > 0.5f * room.width - margin || std::abs(c.y()) > 0.5f * room.depth - margin) return false;
  }
  return true;
}

bool isRoomStructure(const Template& t) {
  return t.class_id == 1 || t.class_id == 2 || t.class_id == 8 || t.class_id == 9 || t.class_id == 11;
}

float wallLength(const Room& room, int wall) { return (wall % 2 == 0) ? room.width : room.depth; }

Pose wallPose(const Room& room, int wall, const Template& t, float along, float gap, float y) {
  const float yaw = wallYaw(wall);
  const Pose w = Pose::floor(wallOrigin(room, wall).x(), wallOrigin(room, wall).z(), yaw);
  const Vec3f p = w.apply(Vec3f(along - t.bounds.center().x(), 0.f, gap - t.bounds.min.z()));
  return Pose::floor(p.x(), p.z(), yaw, y);
}

bool poseFits(const std::vector<Template>& templates, std::span<const ObjectState> objects, const Room& room,
              std::span<const ObjectBox> keep_out, int template_index, const Pose& pose, std::span<const std::int32_t> ignore,
              std::int32_t carrier, float margin) {
  const Template& t = templates[static_cast<std::size_t>(template_index)];
  const ObjectBox box = objectBox(t, pose);
  const bool structure = isRoomStructure(t);
  if (!structure) {
    if (!insideRoom(box, room, 0.005f)) return false;
    for (const auto& k : keep_out)
      if (boxesOverlap(box, k, 0.f)) return false;
  }
  for (const auto& o : objects) {
    if (o.instance == carrier || std::find(ignore.begin(), ignore.end(), o.instance) != ignore.end()) continue;
    const Template& ot = templates[static_cast<std::size_t>(o.template_index)];
    if ((ot.class_id == 1 && ot.kind != Kind::kWallBlock) || ot.class_id == 2) continue;  // walls and floor: bounded by insideRoom
    // carried objects of the tested object's carrier may sit close to it, but not inside it
    if (boxesOverlap(box, objectBox(ot, o.pose), (structure && isRoomStructure(ot)) ? 0.1f : margin)) return false;
  }
  return true;
}

Layout generateLayout(const RoomParams& p, Rng& rng) {
  Layout l;
  l.room.width = f(rng, p.min_width, p.max_width);
  l.room.depth = f(rng, p.min_depth, p.max_depth);
  l.room.height = f(rng, p.min_height, p.max_height);
  if (p.max_surface > 0.f) {
    // scale k of width and depth so that floor + walls = S: w d k^2 + 2 (w + d) h k - S = 0
    const float S = f(rng, p.min_surface, p.max_surface);
    const double a = static_cast<double>(l.room.width) * l.room.depth, b = 2.0 * (l.room.width + l.room.depth) * l.room.height;
    const double k = (-b + std::sqrt(b * b + 4.0 * a * S)) / (2.0 * a);
    l.room.width = std::clamp(static_cast<float>(k * l.room.width), p.min_width, p.max_width);
    l.room.depth = std::clamp(static_cast<float>(k * l.room.depth), p.min_depth, p.max_depth);
  }
  l.room.wall_thickness = p.wall_thickness;
  Placer pl(l, rng, p);
  addStructure(pl, p);
  // big groups first, so they find room
  static constexpr Kind kFittings[] = {Kind::kRefrigerator, Kind::kSink, Kind::kToilet, Kind::kBathtub};
  const int fittings = p.fittings.draw(rng);
  const std::size_t first_fitting = fittings > 0 ? static_cast<std::size_t>(rng.index(std::size(kFittings))) : 0;
  for (int i = 0; i < fittings; ++i) addFitting(pl, kFittings[(first_fitting + static_cast<std::size_t>(i)) % std::size(kFittings)]);
  for (int i = p.beds.draw(rng); i > 0; --i) addBedSet(pl);
  for (int i = p.dining_sets.draw(rng); i > 0; --i) addDiningSet(pl, p);
  for (int i = p.lounges.draw(rng); i > 0; --i) addLounge(pl);
  for (int i = p.desks.draw(rng); i > 0; --i) addDeskSet(pl);
  for (int i = p.counters.draw(rng); i > 0; --i) addAgainstWall(pl, Kind::kCounter);
  for (int i = p.cabinets.draw(rng); i > 0; --i) addAgainstWall(pl, Kind::kCabinet);
  for (int i = p.bookshelves.draw(rng); i > 0; --i) addAgainstWall(pl, Kind::kBookshelf);
  for (int i = p.floor_lamps.draw(rng); i > 0; --i) addLoose(pl, Kind::kFloorLamp, true);
  for (int i = p.boxes.draw(rng); i > 0; --i) addLoose(pl, Kind::kBox, rng.uniform() < 0.5);
  for (int i = p.others.draw(rng); i > 0; --i) addLoose(pl, Kind::kOtherFurniture, false);
  addPictures(pl, p.pictures.draw(rng));
  for (int i = p.shelves.draw(rng); i > 0; --i) addFitting(pl, Kind::kShelves);
  for (int i = p.televisions.draw(rng); i > 0; --i) addOnWall(pl, Kind::kTelevision, 1.0f, 1.3f);
  for (int i = p.whiteboards.draw(rng); i > 0; --i) addOnWall(pl, Kind::kWhiteboard, 0.9f, 1.1f);
  if (p.clutter.max > 0) addClutter(pl, p);  // before the props, so that some of it sits on the supports
  if (p.props_per_support.max > 0 || p.floor_props.max > 0) addProps(pl, p);

  // Templates that ended up unused (a group that never fitted) are dropped, indices remapped.
  std::vector<int> used(l.templates.size(), -1);
  std::vector<Template> kept;
  for (auto& o : l.objects) {
    auto& u = used[static_cast<std::size_t>(o.template_index)];
    if (u < 0) {
      u = static_cast<int>(kept.size());
      kept.push_back(l.templates[static_cast<std::size_t>(o.template_index)]);
    }
    o.template_index = u;
  }
  l.templates = std::move(kept);
  return l;
}

}  // namespace rescan::synth
