// transferLabels on constructed scenes with known labels: static structure, an unmoved object, a moved
// object, a novel object, radii and the normal test.
#include "engine/transfer/transfer.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::transfer {
namespace {

// A floor plane y = 0 on [x0, x1] x [z0, z1] with +Y normals, skipping points inside the given footprints.
PointCloud floorGrid(float x0, float x1, float z0, float z1, float s, float offset, const std::vector<Aabb>& holes = {}) {
  PointCloud pc;
  for (float x = x0 + offset; x <= x1; x += s)
    for (float z = z0 + offset; z <= z1; z += s) {
      bool skip = false;
      for (const auto& h : holes) skip = skip || (x > h.min.x() && x < h.max.x() && z > h.min.z() && z < h.max.z());
      if (skip) continue;
      pc.positions.emplace_back(x, 0.f, z);
      pc.normals.emplace_back(0.f, 1.f, 0.f);
    }
  return pc;
}

// Box surface without its bottom face (a scanner never sees it).
PointCloud boxNoBottom(const Vec3f& mn, const Vec3f& mx, float s) {
  const PointCloud b = fixtures::boxSurface(mn, mx, s);
  PointCloud out;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b.normals[i].y() > -0.5f) out.appendFrom(b, i);
  return out;
}

struct Scene {
  TemporalModel model;
  Arrangement arrangement;  // step 1: dynamic objects only
  PointCloud scan;
  std::vector<std::int32_t> truth_uid;  // per scan point
};

// uid 0: floor (class 2, static). uid 1: chair box (class 5) moved from (1, 1) to (3, 2) and turned 90
// degrees. uid 2: table box (class 7) that did not move. Plus a novel box and a stray point.
Scene makeScene() {
  Scene sc;
  const float s = 0.02f;
  ObjectModel floor{0, 2, floorGrid(0.f, 5.f, 0.f, 4.f, s, 0.f)};
  ObjectModel chair{1, 5, fixtures::boxSurface(Vec3f(-0.2f, 0.f, -0.3f), Vec3f(0.2f, 0.8f, 0.3f), s)};
  ObjectModel table{2, 7, fixtures::boxSurface(Vec3f(-0.4f, 0.f, -0.4f), Vec3f(0.4f, 0.7f, 0.4f), s)};
  sc.model.objects = {floor, chair, table};
  const Pose chair0 = Pose::floor(1.0, 1.0, 0.0), chair1 = Pose::floor(3.0, 2.0, 1.5707963267948966);
  const Pose table_pose = Pose::floor(1.0, 3.0, 0.3);
  sc.model.arrangements.push_back(Arrangement{0, "s0", {{0, Pose(), 1.0}, {1, chair0, 1.0}, {2, table_pose, 1.0}}});
  sc.arrangement = Arrangement{1, "s1", {{1, chair1, 0.9}, {2, table_pose, 0.9}}};

  // The scan: denser and offset sampling, so no scan point coincides with a model point.
  const float ss = 0.013f;
  auto add = [&](const PointCloud& c, std::int32_t uid) {
    for (std::size_t i = 0; i < c.size(); ++i) {
      sc.scan.positions.push_back(c.positions[i]);
      sc.scan.normals.push_back(c.normals[i]);
      sc.truth_uid.push_back(uid);
    }
  };
  const PointCloud chair_scan = transformed(boxNoBottom(Vec3f(-0.2f, 0.f, -0.3f), Vec3f(0.2f, 0.8f, 0.3f), ss), chair1);
  const PointCloud table_scan = transformed(boxNoBottom(Vec3f(-0.4f, 0.f, -0.4f), Vec3f(0.4f, 0.7f, 0.4f), ss), table_pose);
  const PointCloud novel = boxNoBottom(Vec3f(4.0f, 0.f, 0.5f), Vec3f(4.5f, 0.6f, 1.0f), ss);
  std::vector<Aabb> holes = {boundsOf(chair_scan.positions), boundsOf(table_scan.positions), boundsOf(novel.positions)};
  add(floorGrid(0.f, 5.f, 0.f, 4.f, ss, 0.005f, holes), 0);
  add(chair_scan, 1);
  add(table_scan, 2);
  // The novel box: its side faces are > 5 cm from everything except the floor, whose normals differ;
  // only its lowest ring (within 7.5 cm of the floor, normals within 70 degrees: none) could be confused.
  PointCloud novel_high;
  for (std::size_t i = 0; i < novel.size(); ++i)
    if (novel.positions[i].y() > 0.1f) novel_high.appendFrom(novel, i);
  add(novel_high, kNoInstance);
  return sc;
}

TEST(TransferLabels, ConstructedSceneGetsItsKnownLabels) {
  const Scene sc = makeScene();
  const TransferResult r = transferLabels(sc.scan, sc.model, sc.arrangement);
  ASSERT_EQ(r.instance_id.size(), sc.scan.size());
  std::size_t wrong = 0, moved_ok = 0, moved_total = 0, unmoved_wrong = 0, static_wrong = 0;
  for (std::size_t i = 0; i < sc.scan.size(); ++i) {
    const std::int32_t t = sc.truth_uid[i];
    if (r.instance_id[i] != t) ++wrong;
    if (t == 1) {
      ++moved_total;
      moved_ok += r.instance_id[i] == 1;
    }
    if (t == 2) unmoved_wrong += r.instance_id[i] != 2;
    if (t == 0) static_wrong += r.instance_id[i] != 0;
    const std::int32_t cls = t == kNoInstance ? 0 : sc.model.find(t)->class_id;
    if (r.instance_id[i] == t) {
      EXPECT_EQ(r.class_id[i], cls);
    }
    if (r.instance_id[i] == kNoInstance) {
      EXPECT_EQ(r.class_id[i], 0);
      EXPECT_TRUE(std::isinf(r.distance[i]));
      EXPECT_EQ(r.confidence[i], 1.f);
    } else {
      EXPECT_LE(r.distance[i], 0.075f);
      EXPECT_GE(r.confidence[i], 0.5f);
      EXPECT_LE(r.confidence[i], 1.f);
    }
  }
  EXPECT_EQ(unmoved_wrong, 0u);  // objects that did not move keep their labels exactly
  EXPECT_EQ(static_wrong, 0u);   // static structure labelled like the static objects (carried over)
  EXPECT_EQ(moved_ok, moved_total);
  EXPECT_EQ(wrong, 0u);          // the novel box stays unlabelled
  EXPECT_GT(r.labelled_static, 1000u);
  EXPECT_EQ(r.labelled + 0, sc.scan.size() - static_cast<std::size_t>(std::count(sc.truth_uid.begin(), sc.truth_uid.end(), kNoInstance)));
}

TEST(TransferLabels, WithoutCarriedStaticTheFloorStaysUnlabelled) {
  const Scene sc = makeScene();
  TransferParams p;
  p.carry_static = false;
  const TransferResult r = transferLabels(sc.scan, sc.model, sc.arrangement, p);
  EXPECT_EQ(r.labelled_static, 0u);
  for (std::size_t i = 0; i < sc.scan.size(); ++i)
    if (sc.truth_uid[i] == 0) {
      ASSERT_EQ(r.instance_id[i], kNoInstance);
    }
  // effectivePlacements: carried static placements come from the latest arrangement that has them.
  const auto eff = effectivePlacements(sc.model, sc.arrangement, true);
  ASSERT_EQ(eff.size(), 3u);
  EXPECT_EQ(eff[0].uid, 0);
  EXPECT_EQ(eff[1].uid, 1);
  EXPECT_TRUE(eff[1].pose.isApprox(sc.arrangement.placements[0].pose));
}

TEST(TransferLabels, RadiiAndNormalTest) {
  TemporalModel m;
  m.objects = {ObjectModel{3, 5, fixtures::boxSurface(Vec3f(-0.2f, 0.f, -0.2f), Vec3f(0.2f, 0.4f, 0.2f), 0.01f)},
               ObjectModel{4, 1, PointCloud{}}};
  // A wall (static, class 1) at x = 2.
  for (float y = 0.f; y <= 1.f; y += 0.01f)
    for (float z = -0.5f; z <= 0.5f; z += 0.01f) {
      m.objects[1].geometry.positions.emplace_back(2.f, y, z);
      m.objects[1].geometry.normals.emplace_back(-1.f, 0.f, 0.f);
    }
  m.arrangements.push_back(Arrangement{0, "s0", {{3, Pose(), 1.0}, {4, Pose(), 1.0}}});
  const Arrangement arr{1, "s1", {{3, Pose(), 1.0}}};
  PointCloud scan;
  auto add = [&](Vec3f p, Vec3f n) {
    scan.positions.push_back(p);
    scan.normals.push_back(n);
  };
  add(Vec3f(0.f, 0.44f, 0.f), Vec3f::UnitY());         // 4 cm above the top: labelled 3
  add(Vec3f(0.f, 0.46f, 0.f), Vec3f::UnitY());         // 6 cm: beyond 5 cm, unlabelled
  add(Vec3f(0.f, 0.42f, 0.f), -Vec3f::UnitY());        // normal flipped: the top fails the test
  add(Vec3f(1.93f, 0.5f, 0.f), -Vec3f::UnitX());       // 7 cm from the wall: static radius 7.5 cm
  add(Vec3f(1.92f, 0.5f, 0.f), -Vec3f::UnitX());       // 8 cm: unlabelled
  add(Vec3f(0.f, 0.41f, 0.f), Vec3f(0.f, 0.5f, 0.866f));  // 60 degrees off: still within 70
  const TransferResult r = transferLabels(scan, m, arr);
  EXPECT_EQ(r.instance_id[0], 3);
  EXPECT_EQ(r.class_id[0], 5);
  EXPECT_NEAR(r.distance[0], 0.04f, 1e-4f);
  EXPECT_EQ(r.instance_id[1], kNoInstance);
  EXPECT_EQ(r.instance_id[2], kNoInstance);
  EXPECT_EQ(r.instance_id[3], 4);
  EXPECT_EQ(r.class_id[3], 1);
  EXPECT_EQ(r.instance_id[4], kNoInstance);
  EXPECT_EQ(r.instance_id[5], 3);
  // Without scan normals the normal test is skipped.
  scan.normals.clear();
  const TransferResult rn = transferLabels(scan, m, arr);
  EXPECT_EQ(rn.instance_id[2], 3);
}

TEST(TransferLabels, StaticFillLabelsRevealedFloorOnItsPlane) {
  // The model's floor has a 1 m hole where a cabinet stood at t0; the new scan sees the floor there.
  TemporalModel m;
  std::vector<Aabb> hole = {Aabb{Vec3f(1.f, -1.f, 1.f), Vec3f(2.f, 1.f, 2.f)}};
  m.objects = {ObjectModel{0, 2, floorGrid(0.f, 3.f, 0.f, 3.f, 0.02f, 0.f, hole)}};
  m.arrangements.push_back(Arrangement{0, "s0", {{0, Pose(), 1.0}}});
  PointCloud scan;
  auto add = [&](Vec3f p, Vec3f n) {
    scan.positions.push_back(p);
    scan.normals.push_back(n);
  };
  add(Vec3f(1.5f, 0.01f, 1.5f), Vec3f::UnitY());   // on the plane, 50 cm from the nearest model point
  add(Vec3f(1.5f, 0.06f, 1.5f), Vec3f::UnitY());   // 6 cm above it: not floor
  add(Vec3f(1.5f, 0.0f, 1.5f), Vec3f::UnitX());    // on the plane but facing sideways: not floor
  add(Vec3f(4.2f, 0.0f, 1.5f), Vec3f::UnitY());    // beyond the floor's bounds + 0.5 m margin
  const TransferResult r = transferLabels(scan, m, Arrangement{1, "s1", {}});
  EXPECT_EQ(r.instance_id, (std::vector<std::int32_t>{0, kNoInstance, kNoInstance, kNoInstance}));
  EXPECT_EQ(r.class_id[0], 2);
  EXPECT_EQ(r.confidence[0], 0.5f);
  EXPECT_EQ(r.static_filled, 1u);
  TransferParams off;
  off.static_fill_margin = 0.f;
  EXPECT_EQ(transferLabels(scan, m, Arrangement{1, "s1", {}}, off).labelled, 0u);
}

TEST(TransferLabels, DeterministicOnAnyThreadCount) {
  const Scene sc = makeScene();
  TransferResult one;
  {
    const tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = transferLabels(sc.scan, sc.model, sc.arrangement);
  }
  const TransferResult many = transferLabels(sc.scan, sc.model, sc.arrangement);
  EXPECT_EQ(one.instance_id, many.instance_id);
  EXPECT_EQ(one.distance, many.distance);
}

TEST(TransferLabels, BadInputThrows) {
  const Scene sc = makeScene();
  EXPECT_THROW(transferLabels(PointCloud{}, sc.model, sc.arrangement), InvalidArgument);
  Arrangement unknown = sc.arrangement;
  unknown.placements.push_back({77, Pose(), 1.0});
  EXPECT_THROW(transferLabels(sc.scan, sc.model, unknown), InvalidArgument);
  Arrangement twice = sc.arrangement;
  twice.placements.push_back(twice.placements[0]);
  EXPECT_THROW(transferLabels(sc.scan, sc.model, twice), InvalidArgument);
  PointCloud nan = sc.scan;
  nan.positions[3].y() = std::nanf("");
  EXPECT_THROW(transferLabels(nan, sc.model, sc.arrangement), InvalidArgument);
  TransferParams bad;
  bad.max_dist = 0.f;
  EXPECT_THROW(transferLabels(sc.scan, sc.model, sc.arrangement, bad), InvalidArgument);
  EXPECT_THROW(classesOf(sc.model, std::vector<std::int32_t>{1, 99}), InvalidArgument);
  EXPECT_EQ(classesOf(sc.model, std::vector<std::int32_t>{1, kNoInstance, 2, 0}), (std::vector<std::int32_t>{5, 0, 7, 2}));
}

}  // namespace
}  // namespace rescan::transfer
