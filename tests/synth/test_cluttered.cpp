// The cluttered presets: rooms like real annotated rescans (many objects and classes, props that ride on
// their supports, unannotated clutter), mesh-vertex spacing, and rescans that differ (a missing region,
// noise, colour gain); scanStatistics on a hand-made cloud. Small cameras keep the scans fast.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "engine/core/error.h"
#include "engine/synth/dataset_writer.h"
#include "engine/synth/scan_stats.h"
#include "tests/support/fixtures.h"

namespace rescan::synth {
namespace {

bool annotatedObject(const Template& t) { return t.class_id != 0 && t.class_id != 1 && t.class_id != 2; }

const SyntheticScene& clutteredScene(int index) {
  static std::map<int, SyntheticScene> scenes;
  auto it = scenes.find(index);
  if (it == scenes.end())
    it = scenes.emplace(index, generateScene(presetSceneParams(Preset::kCluttered, index), hashIndex(11, static_cast<std::uint64_t>(index)), "c")).first;
  return it->second;
}

TEST(Cluttered, RoomsHoldManyObjectsInManyClasses) {
  // the eight rooms of the preset as writeDataset seeds them (seeds 1-3), and the test rooms
  int rooms = 0, rooms_with_clutter = 0;
  for (int index = 0; index < 32; ++index) {
    const std::uint64_t seed = static_cast<std::uint64_t>(index / 8);
    if (seed == 0 && index >= 5) continue;
    const SyntheticScene generated = seed == 0 ? SyntheticScene{} : generateScene(presetSceneParams(Preset::kCluttered, index % 8),
                                                                                  hashIndex(seed, static_cast<std::uint64_t>(index % 8)), "c");
    const SyntheticScene& s = seed == 0 ? clutteredScene(index % 5) : generated;
    std::size_t objects = 0, carried = 0, clutter = 0;
    std::set<std::int32_t> classes;
    for (const auto& o : s.steps[0].objects) {
      const Template& t = s.templates[static_cast<std::size_t>(o.template_index)];
      if (t.class_id > 0) classes.insert(t.class_id);
      if (t.class_id == 0) ++clutter;
      if (!annotatedObject(t)) continue;
      ++objects;
      carried += o.carrier != kNoInstance;
    }
    SCOPED_TRACE("seed " + std::to_string(seed) + " room " + std::to_string(index % 8));
    // 50-58 drawn, at most 23 classes: a scan then shows the real-room range of 41-62 objects in 13-24
    // classes (the rooms of seeds 1-3 place 46 or more)
    EXPECT_GE(objects, 38u);  // (one crowded test room finds room for 38: its floor is full)
    EXPECT_LE(objects, 58u);
    EXPECT_GE(classes.size(), 15u);
    EXPECT_LE(classes.size(), 23u);
    EXPECT_GE(carried, 8u);  // props on desks, tables, shelves, beds, sofas
    EXPECT_LE(clutter, 6u);  // 4-6 drawn; a crowded room may find room for fewer (the scans top it up)
    rooms_with_clutter += clutter > 0;
    ++rooms;
    EXPECT_EQ(s.steps.size(), 4u);
    const float w = s.room.width, d = s.room.depth;
    EXPECT_LE(std::max(w, d), 7.5f);
    EXPECT_GE(std::min(w, d), 4.5f);
    const float surface = w * d + 2.f * (w + d) * s.room.height;  // floor + walls
    EXPECT_GE(surface, 101.9f);
    EXPECT_LE(surface, 110.1f);
    EXPECT_GE(s.room.height, 2.5f);
    EXPECT_LE(s.room.height, 3.2f);
  }
  EXPECT_GE(rooms_with_clutter, rooms - 2);
}

TEST(Cluttered, PropsRideOnAMovedSupportAndVanishWithARemovedOne) {
  // Over the five rooms' steps: every carried change follows its carrier's motion exactly, and whatever
  // rested on a removed object is removed with it.
  std::size_t rides = 0;
  for (int index = 0; index < 5; ++index) {
    const SyntheticScene& s = clutteredScene(index);
    for (std::size_t k = 1; k < s.steps.size(); ++k) {
      const Step& prev = s.steps[k - 1];
      const Step& now = s.steps[k];
      std::set<std::int32_t> removed;
      for (const auto& c : now.changes)
        if (c.type == ChangeType::kRemoved) removed.insert(c.instance);
      for (const auto& o : prev.objects)
        if (o.carrier != kNoInstance && removed.count(o.carrier)) {
          EXPECT_TRUE(removed.count(o.instance)) << o.instance;
        }
      for (const auto& c : now.changes) {
        if (c.type != ChangeType::kCarried) continue;
        const ObjectState *a0 = prev.find(c.instance), *a1 = now.find(c.instance), *b0 = prev.find(c.other), *b1 = now.find(c.other);
        ASSERT_TRUE(a0 && a1 && b0 && b1);
        // the prop's pose relative to its support is unchanged
        const Pose rel0 = b0->pose.inverse() * a0->pose, rel1 = b1->pose.inverse() * a1->pose;
        EXPECT_LT(rel0.distanceTo(rel1), 1e-5);
        if (b0->pose.floorDistanceTo(b1->pose) > 0.3) ++rides;
      }
    }
  }
  EXPECT_GE(rides, 5u);
}

TEST(Cluttered, UnannotatedClutterHasNoInstanceAndIsNeverScoredAsChanged) {
  const SyntheticScene& s = clutteredScene(1);
  const TriangleMesh& m = s.meshes[0];
  std::size_t unannotated = 0;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    if (m.vertices.class_id[i] == 0) {
      ++unannotated;
      EXPECT_EQ(m.vertices.instance_id[i], kNoInstance);
    }
  EXPECT_GT(unannotated, 0u);
  for (std::size_t k = 0; k < s.steps.size(); ++k) {
    for (std::int32_t id : s.steps[k].changed_since_0)
      EXPECT_NE(s.templates[static_cast<std::size_t>(s.steps[k].find(id)->template_index)].class_id, 0);
    for (const auto& [base, eq] : equivalentInstances(s, static_cast<int>(k)))
      EXPECT_NE(s.templates[static_cast<std::size_t>(s.steps[k].find(base)->template_index)].class_id, 0);
  }
}

TEST(Cluttered, ScanStatisticsOfASmallCaptureLookLikeARealRoom) {
  // One step of one room with a small camera (fast); the spacing and unannotated share do not depend on it.
  ScanParams p = presetScanParams(Preset::kCluttered);
  p.camera.width = 192;
  p.camera.height = 144;
  p.path.min_frames = 30;
  p.path.max_frames = 40;
  p.variation.points_min = p.variation.points_max = 0;  // no repeated walks for the wanted points
  const SyntheticScene& s = clutteredScene(0);
  const ScanResult r = scanScene(s, 1, p, 5);
  const ScanStats st = scanStatistics(r.cloud);
  EXPECT_GT(st.points, 20000u);
  EXPECT_GE(st.median_spacing, 0.023);  // the real-room range: 2.3-2.9 cm
  EXPECT_LE(st.median_spacing, 0.029);
  EXPECT_GE(st.objects, 15u);  // a small capture: fewer objects seen than by a full scan
  EXPECT_GE(st.classes, 12u);
  EXPECT_GT(st.small_object_share, 0.1);
  EXPECT_GE(st.unannotated_share, 0.042);  // topped up to a share drawn in 4.2-4.8 %
  EXPECT_LE(st.unannotated_share, 0.0481);

  // --spacing: a coarser spacing gives a proportionally coarser cloud
  ScanParams pc = scanParamsWithSpacing(Preset::kCluttered, 0.05f);
  pc.variation.points_min = pc.variation.points_max = 0;
  const ScanResult coarse = scanScene(s, 1, pc, 5);
  const ScanStats sc = scanStatistics(coarse.cloud);
  EXPECT_GE(sc.median_spacing, 0.05);
  EXPECT_LE(sc.median_spacing, 0.062);
  EXPECT_LT(sc.points, st.points);
}

TEST(Cluttered, RescansMissARegionAndAreNoisy) {
  PointCloud c;
  for (int x = 0; x < 100; ++x)
    for (int z = 0; z < 100; ++z) {
      c.positions.emplace_back(0.05f * x, 0.f, 0.05f * z);
      c.colors.push_back({100, 100, 100});
      c.class_id.push_back(2);
      c.instance_id.push_back(0);
    }
  ScanVariationParams v;
  v.noise_min = v.noise_max = 0.004f;
  v.color_gain = 0.05f;
  v.missing_min = 0.05f;
  v.missing_max = 0.15f;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    PointCloud a = c;
    varyScan(a, v, 1, seed);
    const double missing = 1.0 - static_cast<double>(a.size()) / static_cast<double>(c.size());
    EXPECT_GE(missing, 0.049);
    EXPECT_LE(missing, 0.151);
    PointCloud b = c;
    varyScan(b, v, 1, seed);
    EXPECT_EQ(a.positions, b.positions);  // deterministic
    for (const auto& col : a.colors) {
      EXPECT_GE(col[0], 95);
      EXPECT_LE(col[0], 105);
    }
  }
  PointCloud first = c;
  varyScan(first, v, 0, 3);  // step 0 is complete
  ASSERT_EQ(first.size(), c.size());
  double sq = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) sq += (first.positions[i] - c.positions[i]).squaredNorm();
  EXPECT_NEAR(std::sqrt(sq / (3.0 * static_cast<double>(c.size()))), 0.004, 0.0003);
  ScanVariationParams bad;
  bad.noise_min = 0.01f;
  bad.noise_max = 0.005f;
  EXPECT_THROW(varyScan(first, bad, 1, 1), InvalidArgument);
}

TEST(Cluttered, RescansKeepTheirPointsInABandAndAFixedUnannotatedShare) {
  // 10 000 floor points (class 2, instance 0), the first 200 unannotated (2 %).
  PointCloud c;
  for (int x = 0; x < 100; ++x)
    for (int z = 0; z < 100; ++z) {
      const bool loose = c.size() < 200;
      c.positions.emplace_back(0.05f * x, 0.f, 0.05f * z);
      c.class_id.push_back(loose ? 0 : 2);
      c.instance_id.push_back(loose ? kNoInstance : 0);
    }
  ScanVariationParams v;
  v.missing_min = 0.05f;
  v.missing_max = 0.15f;
  v.points_min = 8000;
  v.points_max = 8800;
  v.unannotated_min = 0.042f;
  v.unannotated_max = 0.048f;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    PointCloud a = c;
    varyScan(a, v, 1, seed);
    // the missing share moves into [0.12, 0.2] to leave 8000-8800 points, and stays within [0.05, 0.15]
    EXPECT_GE(a.size(), 8499u);
    EXPECT_LE(a.size(), 8800u);
    std::size_t unannotated = 0, floor = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      unannotated += a.class_id[i] == 0 && a.instance_id[i] == kNoInstance;
      floor += a.class_id[i] == 2;
      EXPECT_EQ(a.class_id[i] == 0, a.instance_id[i] == kNoInstance);
    }
    const double share = static_cast<double>(unannotated) / static_cast<double>(a.size());
    EXPECT_GE(share, 0.042);
    EXPECT_LE(share, 0.0481);
    EXPECT_EQ(unannotated + floor, a.size());
  }
  // a first scan over points_max misses a region too; one already unannotated enough is left as it is
  PointCloud first = c;
  v.points_max = 9000;
  v.unannotated_min = v.unannotated_max = 0.01f;
  varyScan(first, v, 0, 2);
  EXPECT_GE(first.size(), 9000u);
  EXPECT_LE(first.size(), 9001u);
  std::size_t unannotated = 0;
  for (std::size_t i = 0; i < first.size(); ++i) unannotated += first.class_id[i] == 0;
  EXPECT_LE(unannotated, 200u);
  v.unannotated_max = 0.005f;
  EXPECT_THROW(varyScan(first, v, 1, 1), InvalidArgument);  // min > max
}

// The floor of a 5 m room, `per_side` points a side, in a scrambled order (a fused cloud has no grid order).
PointCloud scrambledFloor(int per_side) {
  const std::size_t n = static_cast<std::size_t>(per_side) * static_cast<std::size_t>(per_side);
  PointCloud c;
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = (j * 7919) % n;  // 7919 is prime, coprime with both sizes
    const float step = 5.f / static_cast<float>(per_side);
    c.positions.emplace_back(step * static_cast<float>(i / static_cast<std::size_t>(per_side)), 0.f,
                             step * static_cast<float>(i % static_cast<std::size_t>(per_side)));
    c.class_id.push_back(2);
    c.instance_id.push_back(0);
  }
  return c;
}

TEST(Cluttered, TheSameRoomAtAnotherSpacingMissesAndUnannotatesTheSamePlaces) {
  ScanVariationParams v;
  v.missing_min = 0.05f;
  v.missing_max = 0.15f;
  v.unannotated_min = 0.042f;
  v.unannotated_max = 0.048f;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    PointCloud coarse = scrambledFloor(100), fine = scrambledFloor(200);  // 5 cm and 2.5 cm apart
    varyScan(coarse, v, 1, seed);
    varyScan(fine, v, 1, seed);
    // what became of each 5 cm cell: missing (absent), unannotated (class 0) or as it was
    const auto states = [](const PointCloud& c, int per_side) {
      std::vector<int> state(100 * 100, 0);
      for (std::size_t i = 0; i < c.size(); ++i) {
        const int x = static_cast<int>(std::lround(c.positions[i].x() * static_cast<float>(per_side) / 5.f));
        const int z = static_cast<int>(std::lround(c.positions[i].z() * static_cast<float>(per_side) / 5.f));
        if (per_side == 200 && (x % 2 || z % 2)) continue;  // the fine points on the coarse grid
        const int scale = per_side / 100;
        state[static_cast<std::size_t>(x / scale * 100 + z / scale)] = c.class_id[i] == 0 ? 2 : 1;
      }
      return state;
    };
    const std::vector<int> a = states(coarse, 100), b = states(fine, 200);
    std::size_t agree = 0, missing = 0, unannotated = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      agree += a[i] == b[i];
      missing += a[i] == 0;
      unannotated += a[i] == 2;
    }
    EXPECT_GE(missing, 400u) << "seed " << seed;  // the rescan misses at least 5 %
    EXPECT_GE(unannotated, 300u) << "seed " << seed;
    EXPECT_GE(static_cast<double>(agree) / static_cast<double>(a.size()), 0.97) << "seed " << seed;
  }
  // the preset's point budget follows the density
  const ScanParams preset = presetScanParams(Preset::kCluttered);
  const ScanParams half = scanParamsWithSpacing(Preset::kCluttered, preset.spacing / 2.f);
  EXPECT_EQ(half.variation.points_min, 4 * preset.variation.points_min);
  EXPECT_EQ(half.variation.points_max, 4 * preset.variation.points_max);
}

TEST(Cluttered, DatasetOptionsAreChecked) {
  DatasetParams p;
  p.out = fixtures::freshDir();
  p.preset = Preset::kCluttered;
  p.steps = 13;
  EXPECT_THROW(writeDataset(p), InvalidArgument);
  p.steps = 0;
  p.spacing = 0.5f;
  EXPECT_THROW(writeDataset(p), InvalidArgument);
  EXPECT_EQ(parsePreset("cluttered-long"), Preset::kClutteredLong);
  EXPECT_EQ(presetSteps(Preset::kClutteredLong, 0), 10);
  EXPECT_EQ(presetSteps(Preset::kCluttered, 2), 4);
  // the long sequence starts as the short one does
  const SceneParams a = presetSceneParams(Preset::kCluttered, 1), b = presetSceneParams(Preset::kClutteredLong, 1);
  const SyntheticScene sa = generateScene(a, 3, "a"), sb = generateScene(b, 3, "b");
  ASSERT_EQ(sb.steps.size(), 10u);
  for (std::size_t k = 0; k < sa.steps.size(); ++k) EXPECT_EQ(sa.steps[k].objects.size(), sb.steps[k].objects.size());
}

TEST(ScanStats, HandMadeCloud) {
  // A 10 x 10 grid 2 cm apart: spacing 0.02. Instances: wall 0 (class 1, 40 points: not an object),
  // object 1 (class 5, 50 points), object 2 (class 40, 5 points); 5 unannotated points (class 0).
  PointCloud c;
  for (int i = 0; i < 100; ++i) {
    c.positions.emplace_back(0.02f * static_cast<float>(i % 10), 0.f, 0.02f * static_cast<float>(i / 10));
    const std::int32_t cls = i < 40 ? 1 : i < 90 ? 5 : i < 95 ? 40 : 0;
    c.class_id.push_back(cls);
    c.instance_id.push_back(i < 40 ? 0 : i < 90 ? 1 : i < 95 ? 2 : kNoInstance);
  }
  ScanStatsParams p;
  p.small_object_points = 10;
  const ScanStats s = scanStatistics(c, p);
  EXPECT_EQ(s.points, 100u);
  EXPECT_NEAR(s.median_spacing, 0.02, 1e-6);
  EXPECT_EQ(s.objects, 2u);
  EXPECT_EQ(s.classes, 3u);
  EXPECT_DOUBLE_EQ(s.small_object_share, 0.5);
  EXPECT_DOUBLE_EQ(s.median_object_points, 27.5);
  EXPECT_DOUBLE_EQ(s.unannotated_share, 0.05);
  PointCloud unlabelled;
  unlabelled.positions = c.positions;
  EXPECT_THROW(scanStatistics(unlabelled), InvalidArgument);
}

}  // namespace
}  // namespace rescan::synth
