// updateModel and composeModel: the arrangement appended, placed objects fused, novel objects get new
// uids and a class, removed objects keep their history; the model store survives an interrupted write.
#include "engine/transfer/model_update.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "engine/core/error.h"
#include "engine/store/model_store.h"
#include "tests/support/fixtures.h"

namespace rescan::transfer {
namespace {

PointCloud boxNoBottom(const Vec3f& mn, const Vec3f& mx, float s) {
  const PointCloud b = fixtures::boxSurface(mn, mx, s);
  PointCloud out;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b.normals[i].y() > -0.5f) out.appendFrom(b, i);
  return out;
}

PointCloud floorGrid(float x1, float z1, float s, const std::vector<Aabb>& holes) {
  PointCloud pc;
  for (float x = 0.f; x <= x1; x += s)
    for (float z = 0.f; z <= z1; z += s) {
      bool skip = false;
      for (const auto& h : holes) skip = skip || (x > h.min.x() - 0.01f && x < h.max.x() + 0.01f && z > h.min.z() - 0.01f && z < h.max.z() + 0.01f);
      if (!skip) {
        pc.positions.emplace_back(x, 0.f, z);
        pc.normals.emplace_back(0.f, 1.f, 0.f);
      }
    }
  return pc;
}

const Vec3f kChairMin(-0.2f, 0.f, -0.25f), kChairMax(0.2f, 0.8f, 0.25f);
const Vec3f kTableMin(-0.4f, 0.f, -0.4f), kTableMax(0.4f, 0.7f, 0.4f);

struct Fixture {
  TemporalModel model;      // step 0: floor 0, chair 1, table 2, lamp 3
  PointCloud scan;          // step 1, labelled (chair moved, table unmoved, lamp gone, two novel objects)
  Arrangement arrangement;  // step 1: chair, table
  Pose chair1;
};

Fixture makeFixture() {
  Fixture f;
  const float s = 0.01f;
  f.model.objects = {
      ObjectModel{0, 2, floorGrid(5.f, 4.f, 0.02f, {})},
      ObjectModel{1, 5, boxNoBottom(kChairMin, kChairMax, s)},
      ObjectModel{2, 7, boxNoBottom(kTableMin, kTableMax, s)},
      ObjectModel{3, 35, boxNoBottom(Vec3f(-0.1f, 0.f, -0.1f), Vec3f(0.1f, 1.5f, 0.1f), 0.02f)},
  };
  for (auto& o : f.model.objects) {
    o.geometry.class_id.assign(o.geometry.size(), o.class_id);
    o.geometry.instance_id.assign(o.geometry.size(), o.uid);
  }
  const Pose chair0 = Pose::floor(1.0, 1.0, 0.0), table = Pose::floor(1.2, 3.0, 0.2), lamp = Pose::floor(4.5, 3.5, 0.0);
  f.model.arrangements.push_back(Arrangement{0, "s0", {{0, Pose(), 1.0}, {1, chair0, 1.0}, {2, table, 1.0}, {3, lamp, 1.0}}});
  f.chair1 = Pose::floor(3.0, 1.0, 1.2);
  f.arrangement = Arrangement{1, "s1", {{1, f.chair1, 0.8}, {2, table, 0.9}}};

  auto add = [&](const PointCloud& c, std::int32_t cls, std::int32_t uid) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      f.scan.positions.push_back(c.positions[i]);
      f.scan.normals.push_back(c.normals[i]);
      f.scan.class_id.push_back(cls);
      f.scan.instance_id.push_back(uid);
    }
  };
  const float ss = 0.012f;
  const PointCloud chair = transformed(boxNoBottom(kChairMin, kChairMax, ss), f.chair1);
  const PointCloud tab = transformed(boxNoBottom(kTableMin, kTableMax, ss), table);
  // Novel objects: one shaped like the chair (turned), one unlike anything (1.2 x 0.9 x 0.3 m).
  const PointCloud novel_chair = transformed(boxNoBottom(kChairMin, kChairMax, ss), Pose::floor(2.2, 2.0, 0.4));
  const PointCloud novel_odd = boxNoBottom(Vec3f(3.4f, 0.f, 2.6f), Vec3f(4.6f, 0.9f, 2.9f), ss);
  const std::vector<Aabb> holes = {boundsOf(chair.positions), boundsOf(tab.positions), boundsOf(novel_chair.positions),
                                   boundsOf(novel_odd.positions)};
  add(floorGrid(5.f, 4.f, 0.015f, holes), 2, 0);
  add(chair, 5, 1);
  add(tab, 7, 2);
  add(novel_chair, 0, kNoInstance);
  add(novel_odd, 0, kNoInstance);
  // Too small to be an object: 40 stray points.
  for (int i = 0; i < 40; ++i) add(PointCloud{{Vec3f(0.3f + 0.01f * float(i % 5), 1.5f, 0.3f + 0.01f * float(i / 5))}, {Vec3f::UnitY()}}, 0, kNoInstance);
  return f;
}

TEST(UpdateModel, AppendsFusesAndCreatesNewObjects) {
  const Fixture f = makeFixture();
  const UpdateResult r = updateModel(f.model, f.scan, f.arrangement);
  const TemporalModel& m = r.model;
  {  // the objects are fused in parallel: one thread gives the same model
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const UpdateResult serial = updateModel(f.model, f.scan, f.arrangement);
    ASSERT_EQ(serial.model.objects.size(), m.objects.size());
    for (std::size_t o = 0; o < m.objects.size(); ++o) EXPECT_EQ(serial.model.objects[o].geometry, m.objects[o].geometry);
    ASSERT_EQ(serial.model.arrangements.back().placements.size(), m.arrangements.back().placements.size());
    for (std::size_t i = 0; i < m.arrangements.back().placements.size(); ++i)
      EXPECT_TRUE(serial.model.arrangements.back().placements[i].pose.isApprox(m.arrangements.back().placements[i].pose, 0.0));
  }
  ASSERT_EQ(m.arrangements.size(), 2u);
  const Arrangement& a1 = m.arrangements[1];
  EXPECT_EQ(a1.step, 1);
  EXPECT_EQ(a1.scan, "s1");
  // Novel objects: new uids above every old one, classes from the most similar object or otherfurniture.
  ASSERT_EQ(r.new_uids, (std::vector<std::int32_t>{4, 5}));
  ASSERT_NE(m.find(4), nullptr);
  ASSERT_NE(m.find(5), nullptr);
  EXPECT_EQ(m.find(4)->class_id, 5);   // chair-sized
  EXPECT_EQ(m.find(5)->class_id, 39);  // like nothing in the model
  EXPECT_FALSE(m.find(4)->geometry.empty());
  // The placements: floor carried over, chair and table, the new objects at their x-z centroid.
  std::vector<std::int32_t> placed;
  for (const auto& pl : a1.placements) placed.push_back(pl.uid);
  EXPECT_EQ(placed, (std::vector<std::int32_t>{0, 1, 2, 4, 5}));
  EXPECT_NEAR(a1.find(4)->pose.t.x(), 2.2, 0.05);
  EXPECT_NEAR(a1.find(4)->pose.t.z(), 2.0, 0.05);
  EXPECT_DOUBLE_EQ(a1.find(4)->score, 0.4);
  // The removed lamp keeps its geometry and its history.
  ASSERT_NE(m.find(3), nullptr);
  EXPECT_EQ(m.find(3)->geometry, f.model.find(3)->geometry);
  EXPECT_NE(m.arrangements[0].find(3), nullptr);
  EXPECT_EQ(a1.find(3), nullptr);
  // The chair was fused; its refined pose stays on the truth; the labels of new points are set.
  EXPECT_LT(a1.find(1)->pose.distanceTo(f.chair1), 0.01);
  const auto st = std::find_if(r.objects.begin(), r.objects.end(), [](const auto& s) { return s.uid == 1; });
  ASSERT_NE(st, r.objects.end());
  EXPECT_TRUE(st->merged);
  EXPECT_GT(st->points_segment, 1000u);
  EXPECT_GT(st->points_after, 0u);
  const ObjectModel& chair = *m.find(1);
  EXPECT_EQ(chair.geometry.class_id, std::vector<std::int32_t>(chair.geometry.size(), 5));
  EXPECT_EQ(chair.geometry.instance_id, std::vector<std::int32_t>(chair.geometry.size(), 1));
  std::size_t as_new = 0, stray_labelled = 0;
  for (std::size_t i = 0; i < f.scan.size(); ++i) {
    if (f.scan.instance_id[i] != kNoInstance) {
      ASSERT_EQ(r.instance_id[i], f.scan.instance_id[i]);
      continue;
    }
    if (r.instance_id[i] == 4 || r.instance_id[i] == 5) ++as_new;
    if (f.scan.positions[i].y() == 1.5f && r.instance_id[i] != kNoInstance) ++stray_labelled;
  }
  EXPECT_EQ(stray_labelled, 0u);
  EXPECT_EQ(as_new, f.scan.size() - 40 - std::size_t(std::count_if(f.scan.instance_id.begin(), f.scan.instance_id.end(),
                                                                    [](std::int32_t u) { return u != kNoInstance; })));
  // Model completion at step 1: every placed object at its pose.
  const PointCloud c1 = composeModel(m, 1);
  std::size_t expected = 0;
  for (const auto& pl : a1.placements) expected += m.find(pl.uid)->geometry.size();
  EXPECT_EQ(c1.size(), expected);
  ASSERT_EQ(c1.instance_id.size(), c1.size());
  EXPECT_EQ(std::count(c1.instance_id.begin(), c1.instance_id.end(), 3), 0);
  const PointCloud c0 = composeModel(m, 0);
  EXPECT_GT(std::count(c0.instance_id.begin(), c0.instance_id.end(), 3), 0);
  EXPECT_THROW(composeModel(m, 7), InvalidArgument);
  // The chair's geometry at its step-1 pose lies on the scanned chair.
  double far = 0;
  for (std::size_t i = 0; i < c1.size(); ++i)
    if (c1.instance_id[i] == 1) {
      const Vec3f q = f.chair1.inverse().apply(c1.positions[i]);
      const Vec3f d = (q - 0.5f * (kChairMin + kChairMax)).cwiseAbs() - 0.5f * (kChairMax - kChairMin);
      far = std::max<double>(far, d.cwiseMax(0.f).norm());
    }
  EXPECT_LT(far, 0.02);
}

// A new table whose top (a flat slab at 0.7 m) the 4 cm component radius does not connect to its legs: the
// stacked parts are one new object of the table's class; without the stacking the flat top alone is
// rejected as a floor patch and the legs, too thin, are no objects either.
TEST(UpdateModel, StackedPartsOfANewObjectAreOneObject) {
  const Fixture f = makeFixture();
  PointCloud scan;
  auto add = [&](const PointCloud& c, std::int32_t cls, std::int32_t uid) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      scan.positions.push_back(c.positions[i]);
      scan.normals.push_back(c.normals[i]);
      scan.class_id.push_back(cls);
      scan.instance_id.push_back(uid);
    }
  };
  const float ss = 0.012f;
  // The table of the fixture (0.8 x 0.8 m, 0.7 m high) at (3.5, 1.5): a 3 cm top 6 cm above 0.6 m legs.
  const Vec3f c(3.5f, 0.f, 1.5f);
  add(boxNoBottom(c + Vec3f(-0.4f, 0.67f, -0.4f), c + Vec3f(0.4f, 0.7f, 0.4f), ss), 0, kNoInstance);
  for (const float dx : {-0.35f, 0.3f})
    for (const float dz : {-0.35f, 0.3f})
      add(boxNoBottom(c + Vec3f(dx, 0.f, dz), c + Vec3f(dx + 0.05f, 0.6f, dz + 0.05f), ss), 0, kNoInstance);
  add(transformed(boxNoBottom(kChairMin, kChairMax, ss), f.chair1), 5, 1);
  const Arrangement a{1, "s1", {{1, f.chair1, 0.8}}};

  // The fixture's own table is not placed here, and would take the pieces back (test_reidentify.cpp).
  UpdateParams no_reid;
  no_reid.reidentify.enabled = false;
  const UpdateResult r = updateModel(f.model, scan, a, no_reid);
  ASSERT_EQ(r.new_uids.size(), 1u);
  const ObjectModel* table = r.model.find(r.new_uids[0]);
  ASSERT_NE(table, nullptr);
  EXPECT_EQ(table->class_id, 7);  // measures like the model's table
  std::size_t unlabelled = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) unlabelled += r.instance_id[i] == kNoInstance;
  EXPECT_EQ(unlabelled, 0u) << "every part of the table joins it";
  EXPECT_NEAR(r.model.arrangements.back().find(table->uid)->pose.t.x(), 3.5, 0.1);

  UpdateParams no_stack = no_reid;
  no_stack.stack_overlap = 0.f;
  EXPECT_TRUE(updateModel(f.model, scan, a, no_stack).new_uids.empty());
}

// The odd 1.2 x 0.9 x 0.3 m piece was in the previous scan too, unlabelled: lasting clutter, not new.
TEST(UpdateModel, LastingClutterIsNotANewObject) {
  const Fixture f = makeFixture();
  PointCloud previous;  // the previous segmented scan: the odd piece where it is now, without an instance
  for (std::size_t i = 0; i < f.scan.size(); ++i)
    if (f.scan.instance_id[i] == kNoInstance && f.scan.positions[i].x() > 3.3f) previous.appendFrom(f.scan, i);
  ASSERT_GT(previous.size(), 1000u);
  UpdateContext ctx;
  ctx.previous_segmented = &previous;
  const UpdateResult r = updateModel(f.model, f.scan, f.arrangement, {}, ctx);
  ASSERT_EQ(r.new_uids, (std::vector<std::int32_t>{4}));
  EXPECT_EQ(r.model.find(4)->class_id, 5);  // the chair-like one is new
  EXPECT_EQ(r.persistent_components, 1u);
  for (std::size_t i = 0; i < f.scan.size(); ++i) {
    if (f.scan.instance_id[i] == kNoInstance && f.scan.positions[i].x() > 3.3f && f.scan.positions[i].y() > 0.05f) {
      ASSERT_EQ(r.instance_id[i], kNoInstance) << "point " << i;
    }
  }
  // The same piece labelled in the previous scan (an object that was there and left) is no evidence.
  PointCloud labelled = previous;
  labelled.instance_id.assign(labelled.size(), 2);
  ctx.previous_segmented = &labelled;
  EXPECT_EQ(updateModel(f.model, f.scan, f.arrangement, {}, ctx).new_uids.size(), 2u);
  UpdateParams off;
  off.skip_persistent = false;
  ctx.previous_segmented = &previous;
  EXPECT_EQ(updateModel(f.model, f.scan, f.arrangement, off, ctx).new_uids.size(), 2u);
}

// An object that stayed is fused at its previous pose and the pose is never refined.
TEST(UpdateModel, AnUnmovedObjectKeepsItsPoseExactly) {
  Fixture f = makeFixture();
  const Pose nudged = Pose::floor(1.215, 3.01, 0.2);  // the table, 1.8 cm off where the scan shows it
  f.arrangement.placements[1].pose = nudged;
  const UpdateResult refined = updateModel(f.model, f.scan, f.arrangement);
  EXPECT_GT(refined.model.arrangements.back().find(2)->pose.distanceTo(nudged), 0.005);
  UpdateContext ctx;
  ctx.unmoved_uids = {2};
  const UpdateResult kept = updateModel(f.model, f.scan, f.arrangement, {}, ctx);
  EXPECT_TRUE(kept.model.arrangements.back().find(2)->pose.isApprox(nudged));
  EXPECT_TRUE(std::find_if(kept.objects.begin(), kept.objects.end(), [](const auto& s) { return s.uid == 2 && s.merged; }) !=
              kept.objects.end());
}

// The table's model holds its top alone (a first scan that saw it from above); the new scan shows its sides
// alone, which have few points on the model. Moved, such a segment is left out (it might not be the
// table); kept at its pose and in its colour, the table's model takes its sides.
TEST(UpdateModel, AnUnmovedObjectLearnsTheSidesItsModelLacks) {
  Fixture f = makeFixture();
  PointCloud top;
  for (std::size_t i = 0; i < f.model.objects[2].geometry.size(); ++i)
    if (f.model.objects[2].geometry.normals[i].y() > 0.5f) top.appendFrom(f.model.objects[2].geometry, i);
  top.class_id.assign(top.size(), 7);
  top.instance_id.assign(top.size(), 2);
  const Rgb brown{120, 80, 40}, grey{128, 128, 128};
  top.colors.assign(top.size(), brown);
  f.model.objects[2].geometry = top;
  for (ObjectModel& o : f.model.objects)
    if (!o.geometry.hasColors()) o.geometry.colors.assign(o.geometry.size(), grey);
  PointCloud scan;
  for (std::size_t i = 0; i < f.scan.size(); ++i)
    if (f.scan.instance_id[i] != 2 || std::abs(f.scan.normals[i].y()) < 0.5f) scan.appendFrom(f.scan, i);
  scan.colors.resize(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) scan.colors[i] = scan.instance_id[i] == 2 ? brown : grey;
  const auto statsOf = [](const UpdateResult& r) {
    return *std::find_if(r.objects.begin(), r.objects.end(), [](const ObjectFusionStats& s) { return s.uid == 2; });
  };
  const auto heightOf = [](const UpdateResult& r) {
    const Aabb b = boundsOf(r.model.find(2)->geometry.positions);
    return b.max.y() - b.min.y();
  };
  const UpdateResult moved = updateModel(f.model, scan, f.arrangement);
  EXPECT_FALSE(statsOf(moved).merged);
  EXPECT_LT(heightOf(moved), 0.1f);
  UpdateContext ctx;
  ctx.unmoved_uids = {2};
  const UpdateResult kept = updateModel(f.model, scan, f.arrangement, {}, ctx);
  EXPECT_TRUE(statsOf(kept).merged);
  EXPECT_GT(statsOf(kept).points_after, statsOf(kept).points_before);
  EXPECT_GT(heightOf(kept), 0.6f);
  EXPECT_TRUE(kept.model.arrangements.back().find(2)->pose.isApprox(f.arrangement.placements[1].pose));
  // Asking the moved objects' overlap of the unmoved ones too: left out again.
  UpdateParams strict;
  strict.unmoved_min_merge_inliers = strict.fusion.min_merge_inliers;
  EXPECT_FALSE(statsOf(updateModel(f.model, scan, f.arrangement, strict, ctx)).merged);
  // Points of another colour at the kept place are something else: left out.
  PointCloud other = scan;
  for (std::size_t i = 0; i < other.size(); ++i)
    if (other.instance_id[i] == 2) other.colors[i] = Rgb{40, 90, 160};
  EXPECT_FALSE(statsOf(updateModel(f.model, other, f.arrangement, {}, ctx)).merged);
  // And without colours there is no such evidence: left out too.
  PointCloud bare = scan;
  bare.colors.clear();
  EXPECT_FALSE(statsOf(updateModel(f.model, bare, f.arrangement, {}, ctx)).merged);
}

TEST(UpdateModel, OptionsAndBadInput) {
  const Fixture f = makeFixture();
  UpdateParams p;
  p.detect_new = false;
  p.fuse = false;
  const UpdateResult r = updateModel(f.model, f.scan, f.arrangement, p);
  EXPECT_TRUE(r.new_uids.empty());
  EXPECT_EQ(r.model.objects, f.model.objects);
  EXPECT_EQ(r.instance_id, f.scan.instance_id);

  PointCloud unlabelled = f.scan;
  unlabelled.instance_id.clear();
  EXPECT_THROW(updateModel(f.model, unlabelled, f.arrangement), InvalidArgument);
  PointCloud unknown = f.scan;
  unknown.instance_id[0] = 42;
  EXPECT_THROW(updateModel(f.model, unknown, f.arrangement), InvalidArgument);
  Arrangement old_step = f.arrangement;
  old_step.step = 0;
  EXPECT_THROW(updateModel(f.model, f.scan, old_step), InvalidArgument);
  Arrangement bad_uid = f.arrangement;
  bad_uid.placements.push_back({99, Pose(), 1.0});
  EXPECT_THROW(updateModel(f.model, f.scan, bad_uid), InvalidArgument);
  UpdateParams bad_colour;
  bad_colour.unmoved_merge_colour = std::nan("");
  EXPECT_THROW(updateModel(f.model, f.scan, f.arrangement, bad_colour), InvalidArgument);
}

TEST(UpdateModel, InterruptedStoreWriteLeavesTheOldStoreIntact) {
  const Fixture f = makeFixture();
  const auto base = fixtures::freshDir();
  const auto dir = base / "store";
  store::saveModel(f.model, dir);
  UpdateParams p;
  p.fuse = false;  // fast: the store is what is tested here
  const TemporalModel next = updateModel(f.model, f.scan, f.arrangement, p).model;

  // A crash in the middle of saveModel(next) leaves a half-written staging folder beside the store.
  const auto staging = std::filesystem::path(dir.string() + ".tmp-99999-0");
  std::filesystem::create_directories(staging / "objects");
  std::ofstream(staging / "model.json") << "{\"format\": \"rescan-model\", \"vers";
  std::ofstream(staging / "objects" / "chair.1.ply") << "ply\nformat binary_little_endian 1.0\n";
  const TemporalModel loaded = store::loadModel(dir);
  EXPECT_EQ(loaded.objects.size(), f.model.objects.size());
  EXPECT_EQ(loaded.arrangements.size(), 1u);
  EXPECT_EQ(loaded.objects[1].geometry.positions, f.model.objects[1].geometry.positions);

  // A write that fails part-way (a geometry that cannot be written) also leaves the old store.
  TemporalModel broken = next;
  broken.objects.back().geometry.positions[0].x() = std::nanf("");
  EXPECT_THROW(store::saveModel(broken, dir), InvalidArgument);
  EXPECT_EQ(store::loadModel(dir).arrangements.size(), 1u);

  // The next complete write replaces the store whole, whatever was left behind.
  store::saveModel(next, dir);
  const TemporalModel after = store::loadModel(dir);
  EXPECT_EQ(after.arrangements.size(), 2u);
  EXPECT_EQ(after.objects.size(), next.objects.size());
  ASSERT_NE(after.find(5), nullptr);
  EXPECT_EQ(after.find(5)->class_id, 39);
  EXPECT_EQ(after.find(5)->geometry.positions, next.find(5)->geometry.positions);
}

}  // namespace
}  // namespace rescan::transfer
