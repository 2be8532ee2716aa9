#include "engine/store/init_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <vector>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::store {
namespace {

// Points of `scan` with instance `inst`, in scan order (the order initModel keeps).
PointCloud pointsOf(const PointCloud& scan, std::int32_t inst) {
  std::vector<std::uint32_t> idx;
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (scan.instance_id[i] == inst) idx.push_back(static_cast<std::uint32_t>(i));
  return subset(scan, idx);
}

// PointCloud has no operator== (so neither has ObjectModel in practice): compare every attribute.
bool sameCloud(const PointCloud& a, const PointCloud& b) {
  return a.positions == b.positions && a.normals == b.normals && a.colors == b.colors && a.radius == b.radius &&
         a.class_id == b.class_id && a.instance_id == b.instance_id;
}

void appendPoint(PointCloud& c, const Vec3f& p, std::int32_t cls, std::int32_t inst) {
  c.positions.push_back(p);
  c.normals.push_back(Vec3f::UnitY());
  c.class_id.push_back(cls);
  c.instance_id.push_back(inst);
}

TEST(InitModel, SegmentedRoomGivesOneObjectPerInstance) {
  const PointCloud room = fixtures::segmentedRoom();
  const InitResult r = initModel(room, "room_0.ply");
  const TemporalModel& m = r.model;
  ASSERT_EQ(m.objects.size(), 8u);
  const std::int32_t classes[8] = {1, 1, 1, 1, 2, 7, 5, 5};
  for (std::int32_t uid = 0; uid < 8; ++uid) {
    EXPECT_EQ(m.objects[static_cast<std::size_t>(uid)].uid, uid);
    EXPECT_EQ(m.objects[static_cast<std::size_t>(uid)].class_id, classes[uid]) << "uid " << uid;
    EXPECT_EQ(m.objects[static_cast<std::size_t>(uid)].geometry.size(), pointsOf(room, uid).size());
  }
  EXPECT_EQ(r.dropped_instances, 0u);
  EXPECT_EQ(r.unassigned_points, 0u);
  EXPECT_EQ(r.mixed_class_instances, 0u);
  ASSERT_EQ(m.arrangements.size(), 1u);
  EXPECT_EQ(m.arrangements[0].step, 0);
  EXPECT_EQ(m.arrangements[0].scan, "room_0.ply");
  ASSERT_EQ(m.arrangements[0].placements.size(), 8u);
  for (const auto& p : m.arrangements[0].placements) EXPECT_EQ(p.score, 1.0);
  EXPECT_EQ(m.classes, ClassTable::nyu40());
  EXPECT_EQ(m.static_classes, defaultStaticClasses());
  EXPECT_NO_THROW(m.validate());
}

TEST(InitModel, AScanWithoutNormalsGetsThemInTheRoomsContext) {
  PointCloud room = fixtures::segmentedRoom();
  room.normals.clear();
  const InitResult r = initModel(room, "room_0.ply");
  EXPECT_TRUE(r.normals_estimated);
  EXPECT_FALSE(initModel(fixtures::segmentedRoom(), "room_0.ply").normals_estimated);
  // The chairs' and the table's sides face out of the object (into the room), as a scanner's normals do
  // (towards the room's vertical axis alone, 17 % would: the furniture stands around the centre).
  std::size_t sides = 0, outward = 0;
  for (const ObjectModel& o : r.model.objects) {
    ASSERT_EQ(o.geometry.normals.size(), o.geometry.size()) << "uid " << o.uid;
    if (r.model.isStatic(o)) continue;
    for (std::size_t i = 0; i < o.geometry.size(); ++i) {
      const Vec3f& n = o.geometry.normals[i];
      if (std::abs(n.y()) > 0.5f) continue;
      ++sides;
      // Object frame: the x-z centroid is at the origin.
      outward += n.x() * o.geometry.positions[i].x() + n.z() * o.geometry.positions[i].z() > 0.f;
    }
  }
  ASSERT_GT(sides, 100u);
  EXPECT_GT(static_cast<double>(outward) / static_cast<double>(sides), 0.8) << outward << " of " << sides;
}

TEST(InitModel, DynamicObjectsCentredOnFloorWithHeightKept) {
  const PointCloud room = fixtures::segmentedRoom();
  const InitResult r = initModel(room, "room_0.ply");
  for (std::int32_t uid : {5, 6, 7}) {
    const ObjectModel* o = r.model.find(uid);
    ASSERT_NE(o, nullptr);
    ASSERT_FALSE(r.model.isStatic(*o));
    double sx = 0, sz = 0;
    for (const auto& p : o->geometry.positions) {
      sx += p.x();
      sz += p.z();
    }
    EXPECT_NEAR(sx / static_cast<double>(o->geometry.size()), 0.0, 1e-5) << "uid " << uid;
    EXPECT_NEAR(sz / static_cast<double>(o->geometry.size()), 0.0, 1e-5) << "uid " << uid;

    const PointCloud orig = pointsOf(room, uid);
    const Aabb ob = bounds(orig), gb = bounds(o->geometry);
    EXPECT_FLOAT_EQ(gb.min.y(), ob.min.y());
    EXPECT_FLOAT_EQ(gb.max.y(), ob.max.y());
    for (std::size_t i = 0; i < orig.size(); ++i) ASSERT_EQ(o->geometry.positions[i].y(), orig.positions[i].y());

    const Placement* pl = r.model.arrangements[0].find(uid);
    ASSERT_NE(pl, nullptr);
    EXPECT_TRUE(pl->pose.R.isIdentity(0.0));
    EXPECT_EQ(pl->pose.t.y(), 0.0);
    const Vec3f c = ob.center();  // the boxes are symmetric: centroid == box centre
    EXPECT_NEAR(pl->pose.t.x(), c.x(), 1e-4);
    EXPECT_NEAR(pl->pose.t.z(), c.z(), 1e-4);

    // The placement maps the object back onto the scan.
    const PointCloud back = transformed(o->geometry, pl->pose);
    ASSERT_EQ(back.size(), orig.size());
    for (std::size_t i = 0; i < orig.size(); ++i)
      ASSERT_LE((back.positions[i] - orig.positions[i]).cwiseAbs().maxCoeff(), 1e-5f) << "uid " << uid << " point " << i;
    EXPECT_EQ(back.normals, orig.normals);
  }
}

TEST(InitModel, StaticObjectsStayInPlace) {
  const PointCloud room = fixtures::segmentedRoom();
  const InitResult r = initModel(room, "room_0.ply");
  for (std::int32_t uid : {0, 1, 2, 3, 4}) {
    const ObjectModel* o = r.model.find(uid);
    ASSERT_NE(o, nullptr);
    EXPECT_TRUE(r.model.isStatic(*o));
    EXPECT_TRUE(sameCloud(o->geometry, pointsOf(room, uid)));  // bit-identical, scan coordinates
    const Placement* pl = r.model.arrangements[0].find(uid);
    ASSERT_NE(pl, nullptr);
    EXPECT_TRUE(pl->pose.isApprox(Pose::identity(), 0.0));
  }
}

TEST(InitModel, StaticSetIsAParameter) {
  InitParams params;
  params.static_classes = {1, 2, 5};  // chairs static, table dynamic
  const PointCloud room = fixtures::segmentedRoom();
  const InitResult r = initModel(room, "s", params);
  EXPECT_EQ(r.model.static_classes, params.static_classes);
  EXPECT_TRUE(r.model.arrangements[0].find(6)->pose.isApprox(Pose::identity(), 0.0));
  EXPECT_TRUE(sameCloud(r.model.find(6)->geometry, pointsOf(room, 6)));
  EXPECT_FALSE(r.model.arrangements[0].find(5)->pose.isApprox(Pose::identity(), 1e-3));
}

TEST(InitModel, DropsSmallInstancesAndCountsUnassigned) {
  PointCloud room = fixtures::segmentedRoom();
  for (int i = 0; i < 3; ++i) appendPoint(room, Vec3f(0.5f + 0.01f * static_cast<float>(i), 1.0f, 0.5f), 40, 20);
  for (int i = 0; i < 4; ++i) appendPoint(room, Vec3f(1.0f, 1.0f, 0.1f * static_cast<float>(i)), 0, kNoInstance);
  InitParams params;
  params.min_points = 5;
  const InitResult r = initModel(room, "s", params);
  EXPECT_EQ(r.model.objects.size(), 8u);
  EXPECT_EQ(r.model.find(20), nullptr);
  EXPECT_EQ(r.model.arrangements[0].find(20), nullptr);
  EXPECT_EQ(r.dropped_instances, 1u);
  EXPECT_EQ(r.unassigned_points, 4u);

  params.min_points = 3;  // exactly min_points is kept
  const InitResult kept = initModel(room, "s", params);
  ASSERT_NE(kept.model.find(20), nullptr);
  EXPECT_EQ(kept.model.find(20)->geometry.size(), 3u);
  EXPECT_EQ(kept.dropped_instances, 0u);
}

TEST(InitModel, MixedClassTakesMajorityTiesToSmallestId) {
  PointCloud room = fixtures::segmentedRoom();
  std::size_t relabelled = 0;
  for (std::size_t i = 0; i < room.size() && relabelled < 10; ++i)
    if (room.instance_id[i] == 6) {
      room.class_id[i] = 7;
      ++relabelled;
    }
  // A two-against-two instance: class 3 and 39 tie, 3 wins.
  appendPoint(room, Vec3f(3.5f, 0.2f, 3.5f), 39, 30);
  appendPoint(room, Vec3f(3.6f, 0.2f, 3.5f), 3, 30);
  appendPoint(room, Vec3f(3.5f, 0.3f, 3.6f), 39, 30);
  appendPoint(room, Vec3f(3.6f, 0.3f, 3.6f), 3, 30);
  const InitResult r = initModel(room, "s");
  EXPECT_EQ(r.mixed_class_instances, 2u);
  EXPECT_EQ(r.model.find(6)->class_id, 5);
  EXPECT_EQ(r.model.find(30)->class_id, 3);
  // Per-point classes stay as they were.
  std::map<std::int32_t, int> per_point;
  for (auto c : r.model.find(6)->geometry.class_id) ++per_point[c];
  EXPECT_EQ(per_point[7], 10);
  // 3 is static by default: the tied object stays in scan coordinates.
  EXPECT_TRUE(r.model.arrangements[0].find(30)->pose.isApprox(Pose::identity(), 0.0));
}

TEST(InitModel, KeepsEveryPointAttribute) {
  const PointCloud scan = fixtures::randomCloud(3000, 7);
  InitParams params;
  params.static_classes = {};  // all dynamic: every object is moved into its own frame
  const InitResult r = initModel(scan, "random", params);
  std::size_t total = 0;
  for (const auto& o : r.model.objects) {
    const PointCloud orig = pointsOf(scan, o.uid);
    ASSERT_EQ(o.geometry.size(), orig.size());
    EXPECT_EQ(o.geometry.normals, orig.normals);
    EXPECT_EQ(o.geometry.colors, orig.colors);
    EXPECT_EQ(o.geometry.radius, orig.radius);
    EXPECT_EQ(o.geometry.class_id, orig.class_id);
    EXPECT_EQ(o.geometry.instance_id, orig.instance_id);
    const PointCloud back = transformed(o.geometry, r.model.arrangements[0].find(o.uid)->pose);
    for (std::size_t i = 0; i < orig.size(); ++i)
      ASSERT_LE((back.positions[i] - orig.positions[i]).cwiseAbs().maxCoeff(), 1e-5f);
    total += o.geometry.size();
  }
  EXPECT_EQ(total + r.unassigned_points, scan.size());
  EXPECT_GT(r.unassigned_points, 0u);
}

TEST(InitModel, RequiresLabels) {
  PointCloud room = fixtures::segmentedRoom();
  PointCloud no_class = room;
  no_class.class_id.clear();
  EXPECT_THROW(initModel(no_class, "s"), InvalidArgument);
  PointCloud no_inst = room;
  no_inst.instance_id.clear();
  EXPECT_THROW(initModel(no_inst, "s"), InvalidArgument);
  PointCloud bad = room;
  bad.instance_id.pop_back();
  EXPECT_THROW(initModel(bad, "s"), InvalidArgument);
  PointCloud empty;
  empty.class_id = {};
  EXPECT_THROW(initModel(empty, "s"), InvalidArgument);  // no label attributes at all
}

// init refuses what loadModel refuses (TemporalModel::validate), naming the scan: a negative class id, and
// an instance id so large that numbering a new object after it would overflow int32.
TEST(InitModel, RefusesWhatTheLoaderRefusesNamingTheScan) {
  PointCloud negative;
  appendPoint(negative, {0, 0, 0}, -3, 5);
  try {
    initModel(negative, "neg_0.ply");
    ADD_FAILURE() << "negative class accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(fixtures::contains(e.what(), "neg_0.ply")) << e.what();
    EXPECT_TRUE(fixtures::contains(e.what(), "negative class id -3")) << e.what();
  }
  PointCloud huge;
  appendPoint(huge, {0, 0, 0}, 5, 2147483647);
  try {
    initModel(huge, "huge_0.ply");
    ADD_FAILURE() << "instance id 2^31-1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(fixtures::contains(e.what(), "uid 2147483647 is above the largest uid")) << e.what();
  }
  PointCloud top;  // the largest accepted uid still leaves room for a new one
  appendPoint(top, {0, 0, 0}, 5, (1 << 30) - 1);
  const InitResult r = initModel(top, "top_0.ply");
  EXPECT_GT(r.model.nextUid(), r.model.objects.back().uid);
}

TEST(InitModel, ReportsEachUnknownClassOnce) {
  PointCloud c;
  appendPoint(c, {0, 0, 0}, 5, 1);
  appendPoint(c, {1, 0, 0}, 777, 2);
  appendPoint(c, {2, 0, 0}, 777, 2);
  appendPoint(c, {3, 0, 0}, 901, kNoInstance);
  const InitResult r = initModel(c, "s_0.ply");
  EXPECT_EQ(r.unknown_classes, (std::set<std::int32_t>{777, 901}));
}

}  // namespace
}  // namespace rescan::store
