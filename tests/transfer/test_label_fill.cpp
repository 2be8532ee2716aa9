// The label fill: static points take the nearest static label, a missing side of a placed object joins
// it, and a separate new thing on the floor stays unlabelled for the new-object pass.
#include <gtest/gtest.h>

#include "engine/transfer/label_fill.h"
#include "tests/support/fixtures.h"

namespace rescan::transfer {
namespace {

struct Scene {
  PointCloud scan;
  std::vector<std::uint8_t> is_static;
  std::vector<std::int32_t> labels;
  TemporalModel model;
  Arrangement arrangement;
};

// Floor (uid 0, static) at y = 0 over 4 x 4 m; a box object (uid 5) of 0.6 m at (1, 0, 1), of which the
// scan labels only the top; a second, unknown box at (-1, 0, -1), unlabelled.
Scene scene() {
  Scene s;
  for (int i = 0; i < 80; ++i)
    for (int j = 0; j < 80; ++j) s.scan.positions.push_back({-2.f + 0.05f * i, 0.f, -2.f + 0.05f * j});
  const std::size_t floor_n = s.scan.size();
  const PointCloud known = fixtures::boxSurface({0.7f, 0.02f, 0.7f}, {1.3f, 0.62f, 1.3f}, 0.02f);
  const PointCloud unknown = fixtures::boxSurface({-1.3f, 0.02f, -1.3f}, {-0.7f, 0.62f, -0.7f}, 0.02f);
  for (const auto& p : known.positions) s.scan.positions.push_back(p);
  for (const auto& p : unknown.positions) s.scan.positions.push_back(p);
  s.is_static.assign(s.scan.size(), 0);
  s.labels.assign(s.scan.size(), kNoInstance);
  for (std::size_t i = 0; i < floor_n; ++i) {
    s.is_static[i] = 1;
    if (s.scan.positions[i].x() < 0.5f) s.labels[i] = 0;  // half the floor was seen before
  }
  for (std::size_t i = floor_n; i < floor_n + known.size(); ++i)
    if (s.scan.positions[i].y() > 0.6f) s.labels[i] = 5;  // transfer found only the top
  s.model.objects = {{.uid = 0, .class_id = 2, .geometry = {}}, {.uid = 5, .class_id = 7, .geometry = {}}};
  s.model.objects[0].geometry.positions = {{0, 0, 0}};
  // The object's model: a box of the same size in its own frame, centred on the origin.
  s.model.objects[1].geometry = fixtures::boxSurface({-0.3f, 0.02f, -0.3f}, {0.3f, 0.62f, 0.3f}, 0.05f);
  s.arrangement.placements = {{.uid = 0, .pose = Pose::identity(), .score = 1},
                              {.uid = 5, .pose = Pose::floor(1.0, 1.0, 0.0), .score = 1}};
  return s;
}

TEST(LabelFill, StaticFillAndGrowth) {
  Scene s = scene();
  const auto before = s.labels;
  const FillResult r = fillLabels(s.scan, s.is_static, s.model, s.arrangement, s.labels);
  const std::size_t floor_n = 80 * 80;
  // Every floor point within 0.3 m of a labelled one is floor now; farther ones stay unlabelled.
  for (std::size_t i = 0; i < floor_n; ++i) {
    if (s.scan.positions[i].x() < 0.5f + 0.3f - 1e-3f) {
      EXPECT_EQ(s.labels[i], 0) << i;
    } else if (s.scan.positions[i].x() > 0.5f + 0.3f + 1e-3f) {
      EXPECT_EQ(s.labels[i], kNoInstance) << i;
    }
  }
  EXPECT_GT(r.static_filled, 0u);
  // The known box's sides joined it; the unknown box stays unlabelled.
  std::size_t known_labelled = 0, known_total = 0, unknown_labelled = 0;
  for (std::size_t i = floor_n; i < s.scan.size(); ++i) {
    const bool known = s.scan.positions[i].x() > 0.f;
    if (known) {
      ++known_total;
      known_labelled += s.labels[i] == 5;
    } else {
      unknown_labelled += s.labels[i] != kNoInstance;
    }
  }
  EXPECT_EQ(known_labelled, known_total);
  EXPECT_EQ(unknown_labelled, 0u);
  EXPECT_EQ(r.pieces_grown, 1u);
  // Labels that were there are never changed.
  for (std::size_t i = 0; i < before.size(); ++i)
    if (before[i] != kNoInstance) {
      EXPECT_EQ(s.labels[i], before[i]);
    }
}

TEST(LabelFill, GrowthNeedsTheBox) {
  Scene s = scene();
  // Move the placement 1 m away: the box sides are outside the posed box, so nothing grows.
  s.arrangement.placements[1].pose = Pose::floor(2.2, 1.0, 0.0);
  const FillResult r = fillLabels(s.scan, {}, s.model, s.arrangement, s.labels);
  EXPECT_EQ(r.pieces_grown, 0u);
  EXPECT_EQ(r.static_filled, 0u);  // no static mask given
}

// Static furniture (a cabinet: static, and no side of its model thinner than grow_static_min_extent) grows
// like a dynamic object: the sides a new viewpoint shows join it. The floor, flat, never grows.
TEST(LabelFill, StaticFurnitureGrowsToo) {
  Scene s = scene();
  s.model.objects[1].class_id = 3;  // cabinet
  ASSERT_TRUE(s.model.isStatic(s.model.objects[1]));
  const std::size_t floor_n = 80 * 80;
  const auto knownLabelled = [&](const std::vector<std::int32_t>& labels) {
    std::size_t n = 0;
    for (std::size_t i = floor_n; i < s.scan.size(); ++i) n += s.scan.positions[i].x() > 0.f && labels[i] == 5;
    return n;
  };
  std::vector<std::int32_t> labels = s.labels;
  const FillResult r = fillLabels(s.scan, s.is_static, s.model, s.arrangement, labels);
  EXPECT_EQ(r.pieces_grown, 1u);
  std::size_t known_total = 0, unknown_labelled = 0;
  for (std::size_t i = floor_n; i < s.scan.size(); ++i) {
    known_total += s.scan.positions[i].x() > 0.f;
    unknown_labelled += s.scan.positions[i].x() < 0.f && labels[i] != kNoInstance;
  }
  EXPECT_EQ(knownLabelled(labels), known_total);
  EXPECT_EQ(unknown_labelled, 0u);
  // Off, or a cabinet thinner than the extent asked for: its sides stay unlabelled.
  for (const float extent : {0.f, 0.7f}) {
    FillParams p;
    p.grow_static_min_extent = extent;
    labels = s.labels;
    EXPECT_EQ(fillLabels(s.scan, s.is_static, s.model, s.arrangement, labels, p).pieces_grown, 0u) << extent;
    EXPECT_EQ(knownLabelled(labels), knownLabelled(s.labels)) << extent;
  }
}

TEST(LabelFill, RejectsMismatchedSizes) {
  Scene s = scene();
  std::vector<std::int32_t> short_labels(3, kNoInstance);
  EXPECT_THROW(fillLabels(s.scan, s.is_static, s.model, s.arrangement, short_labels), InvalidArgument);
  std::vector<std::uint8_t> short_mask(3, 0);
  EXPECT_THROW(fillLabels(s.scan, short_mask, s.model, s.arrangement, s.labels), InvalidArgument);
  FillParams bad_behind;
  bad_behind.skin_behind = 1.5f;
  EXPECT_THROW(fillLabels(s.scan, s.is_static, s.model, s.arrangement, s.labels, bad_behind), InvalidArgument);
  FillParams bad_depth;
  bad_depth.skin_depth = -0.1f;
  EXPECT_THROW(fillLabels(s.scan, s.is_static, s.model, s.arrangement, s.labels, bad_depth), InvalidArgument);
}

// A re-identified chair whose model (cut from a view that hid its legs) holds only the seat and back: the
// legs in the new scan, below the model's box, join it through the label fill's growth.
TEST(LabelFill, LegsBelowAModelThatLacksThemJoinIt) {
  TemporalModel model;
  model.objects = {{.uid = 0, .class_id = 2, .geometry = {}},
                   {.uid = 7, .class_id = 5, .geometry = fixtures::boxSurface({-0.25f, 0.45f, -0.25f}, {0.25f, 0.9f, 0.25f}, 0.03f)}};
  model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
  Arrangement arrangement;
  const Pose at = Pose::floor(0.5, -0.5, 0.3);
  arrangement.placements = {{.uid = 0, .pose = Pose::identity(), .score = 1.0}, {.uid = 7, .pose = at, .score = 0.8}};
  PointCloud scan = fixtures::floorGrid(3.f, 0.05f);
  const std::size_t floor_n = scan.size();
  const PointCloud seat = transformed(model.objects[1].geometry, at);
  scan = concatenate(scan, seat);
  const std::size_t seat_end = scan.size();
  for (const float x : {-0.22f, 0.22f})
    for (const float z : {-0.22f, 0.22f})
      for (int k = 0; k < 22; ++k) {
        scan.positions.push_back(at.apply(Vec3f(x, 0.02f + 0.02f * k, z)));
        scan.normals.push_back({1.f, 0.f, 0.f});
      }
  std::vector<std::uint8_t> is_static(scan.size(), 0);
  std::vector<std::int32_t> labels(scan.size(), kNoInstance);
  for (std::size_t i = 0; i < floor_n; ++i) {
    is_static[i] = 1;
    labels[i] = 0;
  }
  for (std::size_t i = floor_n; i < seat_end; ++i) labels[i] = 7;
  std::vector<std::int32_t> grown = labels;
  const FillResult r = fillLabels(scan, is_static, model, arrangement, grown);
  EXPECT_EQ(r.grown, scan.size() - seat_end);
  for (std::size_t i = seat_end; i < scan.size(); ++i) EXPECT_EQ(grown[i], 7) << "leg point " << i;
  FillParams old;
  old.grow_below = 0.f;
  std::vector<std::int32_t> kept = labels;
  EXPECT_EQ(fillLabels(scan, is_static, model, arrangement, kept, old).grown, 0u);
  old.grow_below = -1.f;
  EXPECT_THROW(fillLabels(scan, is_static, model, arrangement, kept, old), InvalidArgument);
}

// A chair first seen from behind: its model is the back alone. Scanned now from the front, its seat and
// legs reach beyond that model's box; they join it because the chair with them is no larger than the class's
// largest model (another chair, seen whole). Without such a chair, or with the class test off, they do not.
TEST(LabelFill, APartTheModelLacksJoinsItWhenTheObjectWithItIsNoLargerThanItsClass) {
  const PointCloud back = fixtures::boxSurface({-0.22f, 0.45f, 0.17f}, {0.22f, 0.9f, 0.22f}, 0.02f);
  const PointCloud whole = fixtures::seatAndBack(0.02f);
  TemporalModel model;
  model.objects = {{.uid = 0, .class_id = 2, .geometry = {}}, {.uid = 7, .class_id = 5, .geometry = back},
                   {.uid = 8, .class_id = 5, .geometry = whole}};
  model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
  const Pose at = Pose::floor(0.5, -0.5, 0.3);
  Arrangement arrangement;
  arrangement.placements = {{.uid = 0, .pose = Pose::identity(), .score = 1.0}, {.uid = 7, .pose = at, .score = 0.8},
                            {.uid = 8, .pose = Pose::floor(-2.0, 2.0, 0.0), .score = 0.9}};
  PointCloud scan = fixtures::floorGrid(3.f, 0.05f);
  const std::size_t floor_n = scan.size();
  scan = concatenate(scan, transformed(whole, at));
  std::vector<std::uint8_t> is_static(scan.size(), 0);
  std::vector<std::int32_t> labels(scan.size(), kNoInstance);
  std::size_t missing = 0;
  for (std::size_t i = 0; i < floor_n; ++i) {
    is_static[i] = 1;
    labels[i] = 0;
  }
  for (std::size_t i = floor_n; i < scan.size(); ++i) {
    const Vec3f q = at.inverse().apply(scan.positions[i]);
    if (q.z() > 0.17f - 1e-3f && q.y() > 0.45f - 1e-3f) labels[i] = 7;  // what the back's model explains
    else ++missing;
  }
  ASSERT_GT(missing, 300u);
  std::vector<std::int32_t> grown = labels;
  EXPECT_EQ(fillLabels(scan, is_static, model, arrangement, grown).grown, missing);
  for (std::size_t i = floor_n; i < scan.size(); ++i) EXPECT_EQ(grown[i], 7) << "chair point " << i;
  FillParams box_only;
  box_only.grow_class_slack = 0.f;
  std::vector<std::int32_t> kept = labels;
  EXPECT_EQ(fillLabels(scan, is_static, model, arrangement, kept, box_only).grown, 0u);
  TemporalModel alone = model;
  alone.objects.pop_back();
  Arrangement without = arrangement;
  without.placements.pop_back();
  kept = labels;
  EXPECT_EQ(fillLabels(scan, is_static, alone, without, kept).grown, 0u);
}

// Two boxes side by side, 2 cm apart, their models explaining only their tops: the lower halves form one
// connected piece touching both, which fits neither whole; split along the piece's own links, each half
// joins its box.
TEST(LabelFill, APieceTouchingTwoObjectsIsSplitBetweenThem) {
  const PointCloud box = fixtures::boxSurface({-0.25f, 0.02f, -0.25f}, {0.25f, 0.62f, 0.25f}, 0.02f);
  TemporalModel model;
  model.objects = {{.uid = 0, .class_id = 2, .geometry = {}}, {.uid = 3, .class_id = 29, .geometry = box},
                   {.uid = 4, .class_id = 39, .geometry = box}};
  model.objects[0].geometry.positions = {{0.f, 0.f, 0.f}};
  const Pose a = Pose::floor(0.0, 0.0, 0.0), b = Pose::floor(0.52, 0.0, 0.0);
  Arrangement arrangement;
  arrangement.placements = {{.uid = 0, .pose = Pose::identity(), .score = 1.0}, {.uid = 3, .pose = a, .score = 0.8},
                            {.uid = 4, .pose = b, .score = 0.8}};
  PointCloud scan = concatenate(transformed(box, a), transformed(box, b));
  std::vector<std::int32_t> labels(scan.size(), kNoInstance), owner(scan.size());
  std::size_t lower = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    owner[i] = i < box.size() ? 3 : 4;
    if (scan.positions[i].y() > 0.4f) labels[i] = owner[i];
    else ++lower;
  }
  std::vector<std::int32_t> grown = labels;
  const FillResult r = fillLabels(scan, {}, model, arrangement, grown);
  EXPECT_EQ(r.pieces_grown, 2u);
  EXPECT_EQ(r.grown, lower);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) wrong += grown[i] != owner[i];
  EXPECT_EQ(wrong, 0u);
}


// A wall (uid 1) in the plane z = 0, facing +z, labelled except for a patch where the scan's depth noise
// scatters its points up to 5 cm to both sides (a wavy sheet crossing the plane); beside it a thin flat
// thing 2-5 cm in front of the wall, touching it. No point is static to
// the static-structure pass (the noise is beyond its band).
TEST(LabelFill, NoiseScatteredAboutAWallJoinsItAndAThinThingInFrontOfItDoesNot) {
  PointCloud scan;
  std::vector<std::int32_t> labels;
  std::vector<int> kind;  // 0 wall, 1 noise, 2 thin thing
  const auto add = [&](Vec3f p, std::int32_t label, int k) {
    scan.positions.push_back(p);
    scan.normals.push_back({0.f, 0.f, 1.f});
    labels.push_back(label);
    kind.push_back(k);
  };
  for (int i = 0; i <= 66; ++i)
    for (int j = 0; j <= 66; ++j) {
      const float x = -1.f + 0.03f * i, y = 0.03f * j;
      if (x > 0.35f && x < 0.95f && y > 1.45f && y < 1.95f) continue;  // the noisy patch
      add({x, y, 0.f}, 1, 0);
    }
  for (int i = 0; i <= 62; ++i)
    for (int j = 0; j <= 52; ++j) {
      const float x = 0.33f + 0.01f * i, y = 1.44f + 0.01f * j;
      add({x, y, 0.05f * std::sin(40.f * x)}, kNoInstance, 1);
    }
  for (int i = 0; i <= 30; ++i)
    for (int j = 0; j <= 30; ++j)
      for (const float z : {0.02f, 0.035f, 0.05f}) add({-0.8f + 0.01f * i, 0.2f + 0.01f * j, z}, kNoInstance, 2);
  const std::vector<std::uint8_t> is_static(scan.size(), 0);
  TemporalModel model;
  model.objects = {{.uid = 1, .class_id = 1, .geometry = {}}};
  model.objects[0].geometry.positions = {{-1.f, 0.f, 0.f}, {1.f, 2.f, 0.f}};
  ASSERT_TRUE(model.isStatic(model.objects[0]));
  Arrangement arrangement;
  arrangement.placements = {{.uid = 1, .pose = Pose::identity(), .score = 1}};

  const auto count = [&](const std::vector<std::int32_t>& l, int k) {
    std::size_t all = 0, wall = 0;
    for (std::size_t i = 0; i < l.size(); ++i)
      if (kind[i] == k) {
        ++all;
        wall += l[i] == 1;
      }
    return std::pair{wall, all};
  };
  std::vector<std::int32_t> filled = labels;
  const FillResult r = fillLabels(scan, is_static, model, arrangement, filled);
  const auto [noise_wall, noise_all] = count(filled, 1);
  EXPECT_EQ(noise_wall, noise_all);
  EXPECT_EQ(r.skin, noise_all);
  EXPECT_EQ(count(filled, 2).first, 0u);  // in front of the wall only: an object, not noise
  EXPECT_EQ(count(filled, 0).first, count(filled, 0).second);

  // Off, or a behind share above what the noise has: the patch stays unlabelled.
  for (const float behind : {-1.f, 0.8f}) {
    FillParams p;
    p.skin = behind >= 0.f;
    if (behind >= 0.f) p.skin_behind = behind;
    filled = labels;
    EXPECT_EQ(fillLabels(scan, is_static, model, arrangement, filled, p).skin, 0u) << behind;
    EXPECT_EQ(count(filled, 1).first, 0u) << behind;
  }
  // A scan without normals gives no side to the plane: no skin.
  PointCloud bare = scan;
  bare.normals.clear();
  filled = labels;
  EXPECT_EQ(fillLabels(bare, is_static, model, arrangement, filled).skin, 0u);
}

}  // namespace
}  // namespace rescan::transfer
