// Layout and motion: properties over many seeds and every preset (no scanning, so it is fast).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "engine/core/error.h"
#include "engine/synth/dataset_writer.h"
#include "engine/synth/scene.h"

namespace rescan::synth {
namespace {

constexpr double kRadToDeg = 57.29577951308232;

const Template& tmplOf(const SyntheticScene& s, const ObjectState& o) { return s.templates[static_cast<std::size_t>(o.template_index)]; }

// No vertex of b's posed mesh lies inside a's bounds (in a's object frame) shrunk by `shrink` metres:
// a mesh-level interpenetration test independent of the footprint boxes used for placement.
bool meshInside(const SyntheticScene& s, const ObjectState& a, const ObjectState& b, float shrink) {
  const Template& ta = tmplOf(s, a);
  const Template& tb = tmplOf(s, b);
  const Pose to_a = a.pose.inverse() * b.pose;
  for (const auto& v : tb.mesh.vertices.positions) {
    const Vec3f p = to_a.apply(v);
    if ((p.array() > ta.bounds.min.array() + shrink).all() && (p.array() < ta.bounds.max.array() - shrink).all()) return true;
  }
  return false;
}

std::vector<std::pair<Preset, int>> scenesToTest() {
  std::vector<std::pair<Preset, int>> out;
  for (int i = 0; i < 13; ++i) out.push_back({Preset::kPaper, i});
  out.push_back({Preset::kTiny, 0});
  out.push_back({Preset::kLarge, 0});
  out.push_back({Preset::kLarge, 1});
  return out;
}

TEST(Scene, NoInterpenetrationAtAnyStep) {
  for (auto [preset, index] : scenesToTest())
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      const SyntheticScene s = generateScene(presetSceneParams(preset, index), seed);
      for (std::size_t k = 0; k < s.steps.size(); ++k) {
        const auto& objs = s.steps[k].objects;
        for (std::size_t i = 0; i < objs.size(); ++i) {
          const Template& ti = tmplOf(s, objs[i]);
          const ObjectBox bi = objectBox(ti, objs[i].pose);
          if (!isRoomStructure(ti)) {
            EXPECT_TRUE(insideRoom(bi, s.room, 0.f)) << ti.name << " outside the room, step " << k;
          }
          for (std::size_t j = i + 1; j < objs.size(); ++j) {
            const Template& tj = tmplOf(s, objs[j]);
            if (ti.class_id <= 2 || tj.class_id <= 2) continue;  // walls and floor bound the room
            const ObjectBox bj = objectBox(tj, objs[j].pose);
            const std::string what = ti.name + " / " + tj.name + " step " + std::to_string(k) + " seed " + std::to_string(seed);
            EXPECT_FALSE(boxesOverlap(bi, bj, 0.f)) << what;
            EXPECT_FALSE(meshInside(s, objs[i], objs[j], 0.002f)) << what;
            EXPECT_FALSE(meshInside(s, objs[j], objs[i], 0.002f)) << what;
          }
        }
        // door swing areas stay free of furniture
        for (const auto& o : objs) {
          if (isRoomStructure(tmplOf(s, o))) continue;
          for (const auto& kb : s.keep_out) EXPECT_FALSE(boxesOverlap(objectBox(tmplOf(s, o), o.pose), kb, 0.f));
        }
      }
    }
}

TEST(Scene, RoomsAndGroupsLookLikeRooms) {
  std::size_t chairs_sharing_template = 0, carried = 0, doors = 0;
  for (auto [preset, index] : scenesToTest()) {
    const SyntheticScene s = generateScene(presetSceneParams(preset, index), 3);
    EXPECT_GE(s.room.width, 3.f);
    EXPECT_LE(s.room.width, 10.f);
    EXPECT_GE(s.room.depth, 3.f);
    EXPECT_LE(s.room.depth, 10.f);
    std::map<int, int> per_template;
    std::size_t walls = 0, floors = 0;
    for (const auto& o : s.steps[0].objects) {
      const Template& t = tmplOf(s, o);
      walls += t.class_id == 1;
      floors += t.class_id == 2;
      doors += t.class_id == 8;
      carried += o.carrier != kNoInstance;
      if (t.class_id == 5) ++per_template[o.template_index];
      if (o.carrier != kNoInstance) {
        // resting objects sit on their carrier's top, inside its footprint
        const ObjectState* c = s.steps[0].find(o.carrier);
        ASSERT_NE(c, nullptr);
        const Template& ct = tmplOf(s, *c);
        EXPECT_NEAR(o.pose.t.y(), c->pose.t.y() + ct.support_height, 1e-5);
        const Vec3f local = c->pose.inverse().apply(o.pose.t.cast<float>());
        EXPECT_LE(std::abs(local.x()), ct.support_half.x() + 1e-4f);
        EXPECT_LE(std::abs(local.z()), ct.support_half.y() + 1e-4f);
      }
    }
    EXPECT_EQ(walls, 4u);
    EXPECT_EQ(floors, 1u);
    for (auto [t, n] : per_template) chairs_sharing_template += n >= 2;
    if (preset == Preset::kLarge) {
      EXPECT_GE(s.steps[0].objects.size(), 45u);  // 40+ objects besides structure
    }
  }
  EXPECT_GT(chairs_sharing_template, 5u);  // identical chairs around tables and desks
  EXPECT_GT(carried, 5u);
  EXPECT_GT(doors, 10u);
}

TEST(Scene, ChangesAreConsistentWithPoses) {
  std::map<ChangeType, std::size_t> seen;
  for (auto [preset, index] : scenesToTest())
    for (std::uint64_t seed = 1; seed <= 4; ++seed) {
      const SyntheticScene s = generateScene(presetSceneParams(preset, index), seed);
      std::set<std::int32_t> ever;
      for (const auto& o : s.steps[0].objects) ever.insert(o.instance);
      for (std::size_t k = 1; k < s.steps.size(); ++k) {
        const Step& prev = s.steps[k - 1];
        const Step& cur = s.steps[k];
        std::map<std::int32_t, const Change*> by_instance;
        for (const auto& c : cur.changes) {
          EXPECT_TRUE(by_instance.emplace(c.instance, &c).second) << "two changes for instance " << c.instance;
          ++seen[c.type];
        }
        for (const auto& c : cur.changes) {
          const ObjectState* a = prev.find(c.instance);
          const ObjectState* b = cur.find(c.instance);
          switch (c.type) {
            case ChangeType::kRemoved:
              EXPECT_NE(a, nullptr);
              EXPECT_EQ(b, nullptr);
              break;
            case ChangeType::kNew:
              EXPECT_EQ(a, nullptr);
              ASSERT_NE(b, nullptr);
              EXPECT_GT(c.instance, *ever.rbegin()) << "new ids are never reused";
              break;
            default: {
              ASSERT_NE(a, nullptr);
              ASSERT_NE(b, nullptr);
              EXPECT_NEAR(c.distance, a->pose.floorDistanceTo(b->pose), 1e-9);
              EXPECT_NEAR(c.yaw_deg, a->pose.rotationAngleTo(b->pose) * kRadToDeg, 1e-6);
              EXPECT_GE(c.yaw_deg, 0.0);
              EXPECT_LE(c.yaw_deg, 180.0 + 1e-9);
              EXPECT_NEAR(a->pose.t.y(), b->pose.t.y(), 1e-9) << "objects move on the floor";
              EXPECT_FALSE(tmplOf(s, *a).is_static);
              if (c.type == ChangeType::kMoved) {
                EXPECT_GE(c.distance, 0.2 - 1e-9);
                EXPECT_LE(c.distance, 3.0 + 1e-9);
              }
              if (c.type == ChangeType::kSwapped) {
                const ObjectState* pa = prev.find(c.other);
                ASSERT_NE(pa, nullptr);
                EXPECT_EQ(pa->template_index, a->template_index) << "only identical objects swap";
                EXPECT_TRUE(b->pose.isApprox(pa->pose, 1e-12));
              }
              if (c.type == ChangeType::kCarried) {
                // same pose relative to the carrier before and after
                EXPECT_EQ(c.other, b->carrier);
                const ObjectState* ca = prev.find(c.other);
                const ObjectState* cb = cur.find(c.other);
                ASSERT_NE(ca, nullptr);
                ASSERT_NE(cb, nullptr);
                EXPECT_TRUE((ca->pose.inverse() * a->pose).isApprox(cb->pose.inverse() * b->pose, 1e-9));
                ASSERT_TRUE(by_instance.count(c.other)) << "a carried object's carrier changed too";
              }
            }
          }
        }
        // everything else stayed exactly; carried objects follow their carrier; a removed carrier takes its load
        for (const auto& o : cur.objects) {
          const ObjectState* a = prev.find(o.instance);
          if (!a) continue;
          EXPECT_EQ(a->template_index, o.template_index) << "labels persist";
          EXPECT_EQ(a->carrier, o.carrier);
          if (!by_instance.count(o.instance)) {
            EXPECT_TRUE(a->pose.isApprox(o.pose, 0.0)) << "instance " << o.instance << " should stay";
          }
          if (o.carrier != kNoInstance) {
            EXPECT_NE(cur.find(o.carrier), nullptr);
          }
        }
        for (const auto& o : prev.objects) {
          if (cur.find(o.instance)) continue;
          EXPECT_TRUE(by_instance.count(o.instance) && by_instance[o.instance]->type == ChangeType::kRemoved);
        }
        // changed_since_0, recomputed
        std::vector<std::int32_t> expect;
        for (const auto& o : cur.objects) {
          const ObjectState* f = s.steps[0].find(o.instance);
          if (f && (f->pose.distanceTo(o.pose) > 0.01 || f->pose.rotationAngleTo(o.pose) * kRadToDeg > 1.0)) expect.push_back(o.instance);
        }
        EXPECT_EQ(cur.changed_since_0, expect);
        for (const auto& o : cur.objects) ever.insert(o.instance);
        EXPECT_LT(*ever.rbegin(), 255);
      }
    }
  EXPECT_GT(seen[ChangeType::kMoved], 20u);
  EXPECT_GT(seen[ChangeType::kSwapped], 10u);
  EXPECT_GT(seen[ChangeType::kCarried], 3u);
  EXPECT_GT(seen[ChangeType::kRemoved], 5u);
  EXPECT_GT(seen[ChangeType::kNew], 5u);
}

TEST(Scene, EquivalencesListExactlyTheIdenticalObjects) {
  const SyntheticScene s = generateScene(presetSceneParams(Preset::kPaper, 2), 5);
  for (std::size_t k = 0; k < s.steps.size(); ++k) {
    const auto eq = equivalentInstances(s, static_cast<int>(k));
    for (const auto& a : s.steps[k].objects)
      for (const auto& b : s.steps[k].objects) {
        if (a.instance == b.instance) continue;
        const bool same_geometry = tmplOf(s, a).mesh.vertices.positions == tmplOf(s, b).mesh.vertices.positions &&
                                   tmplOf(s, a).mesh.faces == tmplOf(s, b).mesh.faces;
        const bool listed = eq.count(a.instance) && std::count(eq.at(a.instance).begin(), eq.at(a.instance).end(), b.instance);
        // walls are each their own structure even when two happen to have the same size
        if (tmplOf(s, a).class_id == 1) {
          EXPECT_FALSE(listed);
          continue;
        }
        EXPECT_EQ(listed, same_geometry) << tmplOf(s, a).name << " " << a.instance << " vs " << tmplOf(s, b).name << " " << b.instance;
      }
  }
  EXPECT_FALSE(equivalentInstances(s, 0).empty());
}

TEST(Scene, StepMeshCarriesLabels) {
  const SyntheticScene s = generateScene(presetSceneParams(Preset::kTiny, 0), 2);
  ASSERT_EQ(s.meshes.size(), s.steps.size());
  for (std::size_t k = 0; k < s.steps.size(); ++k) {
    const TriangleMesh& m = s.meshes[k];
    m.validate();
    std::map<std::int32_t, std::int32_t> cls;
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
      auto [it, fresh] = cls.emplace(m.vertices.instance_id[v], m.vertices.class_id[v]);
      EXPECT_EQ(it->second, m.vertices.class_id[v]);
    }
    EXPECT_EQ(cls.size(), s.steps[k].objects.size());
    for (const auto& o : s.steps[k].objects) EXPECT_EQ(cls.at(o.instance), tmplOf(s, o).class_id);
  }
}

TEST(Scene, DeterministicAndSeedDependent) {
  const auto p = presetSceneParams(Preset::kPaper, 1);
  const SyntheticScene a = generateScene(p, 42), b = generateScene(p, 42), c = generateScene(p, 43);
  EXPECT_EQ(truthJson(a, "paper", 1, {}), truthJson(b, "paper", 1, {}));
  EXPECT_NE(truthJson(a, "paper", 1, {}), truthJson(c, "paper", 1, {}));
  SceneParams bad = p;
  bad.steps = 0;
  EXPECT_THROW(generateScene(bad, 1), InvalidArgument);
}

}  // namespace
}  // namespace rescan::synth
