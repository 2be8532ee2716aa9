// Colour modes: stable instance palette, semantic legend colours, errors and changes.
#include "render/colors.h"

#include <gtest/gtest.h>

#include <set>

#include "engine/core/error.h"

namespace rescan::render {
namespace {

TEST(InstanceColor, FixedPerUidAndIndependentOfOrder) {
  const Rgb c7 = instanceColor(7);
  EXPECT_EQ(instanceColor(7), c7);
  PointCloud a, b;
  a.positions = {Vec3f::Zero(), Vec3f::Ones()};
  a.instance_id = {7, 3};
  b.positions = a.positions;
  b.instance_id = {3, 7};
  const auto ca = instanceColors(a), cb = instanceColors(b);
  EXPECT_EQ(ca[0], cb[1]);
  EXPECT_EQ(ca[1], cb[0]);
  EXPECT_EQ(ca[0], c7);
  EXPECT_EQ(instanceColor(kNoInstance), kNoLabelColor);
  EXPECT_EQ(instanceColor(kPlyNoInstance), kNoLabelColor);
  // 64 uids: nearly all distinct and none too dark or grey.
  std::set<Rgb> seen;
  for (int u = 0; u < 64; ++u) {
    const Rgb c = instanceColor(u);
    seen.insert(c);
    const int mx = std::max({c[0], c[1], c[2]}), mn = std::min({c[0], c[1], c[2]});
    EXPECT_GE(mx, 170) << u;
    EXPECT_GE(mx - mn, 70) << u;  // saturated
  }
  EXPECT_GE(seen.size(), 62u);
}

TEST(InstanceColor, StaticClassesArePale) {
  PointCloud c;
  c.positions = {Vec3f::Zero(), Vec3f::Ones()};
  c.instance_id = {4, 5};
  c.class_id = {1, 5};  // wall (static), chair
  const StaticClassSet st = defaultStaticClasses();
  const auto colors = instanceColors(c, &st);
  EXPECT_EQ(colors[0], paleColor(instanceColor(4)));
  EXPECT_EQ(colors[1], instanceColor(5));
  EXPECT_EQ(instanceColors(c)[0], instanceColor(4));
}

TEST(SemanticColors, LegendColoursOfTheClassTable) {
  PointCloud c;
  c.positions = {Vec3f::Zero(), Vec3f::Ones(), Vec3f::Zero()};
  c.class_id = {5, 0, 5};
  const ClassTable t = ClassTable::nyu40();
  const auto colors = semanticColors(c, t);
  EXPECT_EQ(colors[0], t.color(5));
  EXPECT_EQ(colors[1], kNoLabelColor);
  const auto legend = semanticLegend(c, t);
  ASSERT_EQ(legend.size(), 1u);
  EXPECT_EQ(legend[0].label, "chair");
  EXPECT_EQ(legend[0].color, t.color(5));
  PointCloud bare;
  bare.positions = {Vec3f::Zero()};
  EXPECT_EQ(rgbColors(bare)[0], kDefaultPointColor);
  EXPECT_EQ(semanticColors(bare, t)[0], kNoLabelColor);
}

TEST(ErrorKinds, EachCase) {
  PointCloud gt, pred;
  gt.positions.assign(5, Vec3f::Zero());
  gt.class_id = {5, 5, 5, 5, 0};
  gt.instance_id = {7, 7, 7, 7, kNoInstance};
  pred.positions = gt.positions;
  pred.class_id = {5, 5, 7, 0, 3};
  pred.instance_id = {7, 8, 7, kNoInstance, 2};
  const auto k = errorKinds(pred, gt);
  ASSERT_EQ(k.size(), 5u);
  EXPECT_EQ(k[0], ErrorKind::kCorrect);
  EXPECT_EQ(k[1], ErrorKind::kWrongInstance);
  EXPECT_EQ(k[2], ErrorKind::kWrongClass);
  EXPECT_EQ(k[3], ErrorKind::kMissed);
  EXPECT_EQ(k[4], ErrorKind::kIgnored);
  const ErrorCounts n = countErrors(k);
  EXPECT_EQ(n.correct, 1u);
  EXPECT_EQ(n.ignored, 1u);
  EXPECT_DOUBLE_EQ(n.accuracy(), 0.25);
  EXPECT_EQ(errorColors(k)[2], errorColor(ErrorKind::kWrongClass));
  std::set<Rgb> distinct;
  for (const auto& e : errorLegend()) distinct.insert(e.color);
  EXPECT_EQ(distinct.size(), 5u);
  pred.positions.pop_back();
  pred.class_id.pop_back();
  pred.instance_id.pop_back();
  EXPECT_THROW(errorKinds(pred, gt), InvalidArgument);
  PointCloud unlabelled;
  unlabelled.positions = gt.positions;
  EXPECT_THROW(errorKinds(unlabelled, gt), InvalidArgument);
}

TEST(Changes, MovedNewRemovedUnchanged) {
  Arrangement prev, cur;
  prev.step = 0;
  cur.step = 1;
  prev.placements = {{1, Pose::floor(0, 0, 0), 1.0}, {2, Pose::floor(1, 1, 0), 1.0}, {3, Pose::floor(2, 2, 0), 1.0},
                     {4, Pose::floor(3, 3, 0), 1.0}, {6, Pose::floor(5, 5, 0), 1.0}};
  cur.placements = {{1, Pose::floor(0.01, 0, 0), 1.0},   // jitter below 3 cm: unchanged
                    {2, Pose::floor(1.5, 1, 0), 1.0},    // moved 0.5 m
                    {3, Pose::floor(2, 2, 0.5), 1.0},    // turned 0.5 rad
                    {5, Pose::floor(4, 4, 0), 1.0},      // new; 4 removed
                    {6, Pose::floor(5.04, 5, 0), 1.0}};  // 4 cm: moved, as the step records say (MotionTolerance)
  const auto ch = changesBetween(&prev, cur);
  ASSERT_EQ(ch.size(), 6u);
  EXPECT_EQ(ch.at(6), ChangeKind::kMoved);
  EXPECT_EQ(ch.at(1), ChangeKind::kUnchanged);
  EXPECT_EQ(ch.at(2), ChangeKind::kMoved);
  EXPECT_EQ(ch.at(3), ChangeKind::kMoved);
  EXPECT_EQ(ch.at(4), ChangeKind::kRemoved);
  EXPECT_EQ(ch.at(5), ChangeKind::kNew);
  const auto first = changesBetween(nullptr, cur);
  for (const auto& [uid, k] : first) EXPECT_EQ(k, ChangeKind::kUnchanged) << uid;
  PointCloud c;
  c.positions.assign(3, Vec3f::Zero());
  c.instance_id = {2, 5, 99};
  const auto colors = changeColors(c, ch);
  EXPECT_EQ(colors[0], changeColor(ChangeKind::kMoved));
  EXPECT_EQ(colors[1], changeColor(ChangeKind::kNew));
  EXPECT_EQ(colors[2], kNoLabelColor);
  ChangeParams bad;
  bad.moved.distance = -1;
  EXPECT_THROW(changesBetween(&prev, cur, bad), InvalidArgument);
}

TEST(ColorMode, ParseAndName) {
  for (ColorMode m : {ColorMode::kRgb, ColorMode::kInstance, ColorMode::kSemantic, ColorMode::kError, ColorMode::kChanges})
    EXPECT_EQ(parseColorMode(colorModeName(m)), m);
  EXPECT_THROW(parseColorMode("rainbow"), InvalidArgument);
}

}  // namespace
}  // namespace rescan::render
