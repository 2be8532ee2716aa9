// estimateColourGain / removeColourGain: a rescan's per-channel colour gain measured on the surfaces it
// shares with the reference (the model's static structure), robust to objects that stand against them now,
// and divided out again.
#include "engine/points/colour_gain.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "tests/points/thread_helpers.h"
#include "tests/support/fixtures.h"

namespace rescan::points {
namespace {

// A floor and two walls, 2 cm apart, each point with its own colour (a textured room).
PointCloud texturedRoom() {
  PointCloud c = concatenate(fixtures::boxSurface({0.f, -0.02f, 0.f}, {4.f, 0.f, 3.f}, 0.02f),
                             fixtures::boxSurface({-0.02f, 0.f, 0.f}, {0.f, 2.5f, 3.f}, 0.02f));
  Rng rng(7);
  c.colors.resize(c.size());
  for (Rgb& q : c.colors)
    for (int k = 0; k < 3; ++k) q[k] = static_cast<std::uint8_t>(40 + rng.uniform() * 170);
  return c;
}

// The same surfaces scanned again: every point moved by up to 5 mm, each channel scaled by `gain`.
PointCloud rescanned(const PointCloud& room, const Vec3f& gain) {
  PointCloud c = room;
  Rng rng(11);
  for (Vec3f& p : c.positions) p += Vec3f(float(rng.uniform() - 0.5), float(rng.uniform() - 0.5), float(rng.uniform() - 0.5)) * 0.01f;
  for (Rgb& q : c.colors)
    for (int k = 0; k < 3; ++k) q[k] = static_cast<std::uint8_t>(std::lround(std::min(255.f, q[k] * gain[k])));
  return c;
}

TEST(ColourGain, TheRescansGainIsMeasuredAndDividedOut) {
  const PointCloud room = texturedRoom();
  const Vec3f truth(1.08f, 0.93f, 0.97f);
  PointCloud scan = rescanned(room, truth);
  const ColourGain g = estimateColourGain(scan, room);
  ASSERT_TRUE(g.estimated);
  EXPECT_GT(g.pairs, 10000u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.gain[k], truth[k], 0.01) << "channel " << k;
  removeColourGain(scan, g);
  double worst = 0.0;
  for (std::size_t i = 0; i < scan.size(); ++i)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(scan.colors[i][k]) - double(room.colors[i][k])));
  EXPECT_LE(worst, 3.0);
}

TEST(ColourGain, TheSameOnAnyThreadCount) {
  const PointCloud room = texturedRoom();
  const PointCloud scan = rescanned(room, Vec3f(1.08f, 0.93f, 0.97f));
  const ColourGain one = testing::withThreads(1, [&] { return estimateColourGain(scan, room); });
  const ColourGain all = estimateColourGain(scan, room);
  ASSERT_TRUE(one.estimated);
  EXPECT_EQ(one.pairs, all.pairs);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(one.gain[k], all.gain[k]) << "channel " << k;
}

TEST(ColourGain, ObjectsStandingAgainstTheStructureDoNotMoveTheEstimate) {
  const PointCloud room = texturedRoom();
  const Vec3f truth(0.95f, 1.04f, 1.0f);
  PointCloud scan = rescanned(room, truth);
  // A third of the floor now covered by red furniture, its points within a centimetre of the floor.
  std::size_t covered = 0;
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (scan.positions[i].y() < 0.005f && scan.positions[i].x() > 2.6f) {
      scan.colors[i] = Rgb{230, 30, 30};
      ++covered;
    }
  ASSERT_GT(double(covered), 0.15 * double(scan.size()));
  const ColourGain g = estimateColourGain(scan, room);
  ASSERT_TRUE(g.estimated);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.gain[k], truth[k], 0.02) << "channel " << k;
}

TEST(ColourGain, WithoutEvidenceTheColoursStayAsScanned) {
  const PointCloud room = texturedRoom();
  PointCloud scan = rescanned(room, Vec3f(1.1f, 1.1f, 1.1f));
  // No colours on one side.
  PointCloud bare = room;
  bare.colors.clear();
  EXPECT_FALSE(estimateColourGain(scan, bare).estimated);
  EXPECT_FALSE(estimateColourGain(bare, room).estimated);
  // Surfaces the reference does not have: no pairs.
  PointCloud away = scan;
  for (Vec3f& p : away.positions) p += Vec3f(0.f, 10.f, 0.f);
  const ColourGain none = estimateColourGain(away, room);
  EXPECT_FALSE(none.estimated);
  EXPECT_EQ(none.pairs, 0u);
  EXPECT_EQ(none.gain, Vec3f::Ones());
  const PointCloud before = away;
  removeColourGain(away, none);
  EXPECT_EQ(away.colors, before.colors);
  // A channel too dark to measure keeps gain 1.
  PointCloud dark = room;
  for (Rgb& q : dark.colors) q[2] = 5;
  PointCloud dark_scan = rescanned(dark, Vec3f(1.05f, 1.05f, 1.5f));
  const ColourGain d = estimateColourGain(dark_scan, dark);
  ASSERT_TRUE(d.estimated);
  EXPECT_NEAR(d.gain[0], 1.05f, 0.01);
  EXPECT_EQ(d.gain[2], 1.f);
}

TEST(ColourGain, BadParametersThrow) {
  const PointCloud room = texturedRoom();
  ColourGainParams p;
  p.radius = 0.f;
  EXPECT_THROW(estimateColourGain(room, room, p), InvalidArgument);
  p = {};
  p.radius = std::nanf("");
  EXPECT_THROW(estimateColourGain(room, room, p), InvalidArgument);
  p = {};
  p.min_pairs = 0;
  EXPECT_THROW(estimateColourGain(room, room, p), InvalidArgument);
  p = {};
  p.max_gain = 0.5f;
  EXPECT_THROW(estimateColourGain(room, room, p), InvalidArgument);
}

}  // namespace
}  // namespace rescan::points
