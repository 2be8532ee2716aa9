// Median point spacing (spacing.h): grids of known spacing, strides, degenerate input.
#include "engine/points/spacing.h"

#include <gtest/gtest.h>

#include <vector>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "tests/points/thread_helpers.h"

namespace rescan::points {
namespace {

std::vector<Vec3f> grid(float step, int n) {
  std::vector<Vec3f> p;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) p.emplace_back(step * float(i), 0.f, step * float(j));
  return p;
}

TEST(Spacing, AGridsSpacingIsItsStep) {
  EXPECT_NEAR(medianSpacing(grid(0.01f, 60)), 0.01, 1e-6);
  EXPECT_NEAR(medianSpacing(grid(0.025f, 60)), 0.025, 1e-6);
  EXPECT_NEAR(medianSpacing(grid(0.025f, 60), spacingStride(3600, 100)), 0.025, 1e-6);
  EXPECT_EQ(spacingStride(3600, 100), 36u);
  EXPECT_EQ(spacingStride(50, 100), 1u);
}

TEST(Spacing, TheSameOnAnyThreadCount) {
  // An irregular cloud, so that the median depends on which distances are gathered.
  Rng rng(3);
  std::vector<Vec3f> p;
  for (int i = 0; i < 20000; ++i) p.emplace_back(float(rng.uniform()), float(rng.uniform()) * 0.5f, float(rng.uniform()));
  const double one = testing::withThreads(1, [&] { return medianSpacing(p, 3); });
  EXPECT_GT(one, 0.0);
  EXPECT_EQ(one, medianSpacing(p, 3));
}

TEST(Spacing, DegenerateInput) {
  EXPECT_EQ(medianSpacing(std::vector<Vec3f>{}), 0.0);
  EXPECT_EQ(medianSpacing(std::vector<Vec3f>{{0.f, 0.f, 0.f}}), 0.0);
  EXPECT_EQ(medianSpacing(std::vector<Vec3f>{{0.f, 0.f, 0.f}, {3.f, 0.f, 0.f}}), 0.0);  // no neighbour within 0.5 m
  EXPECT_THROW(medianSpacing(grid(0.01f, 3), 0), InvalidArgument);
  EXPECT_THROW(medianSpacing(grid(0.01f, 3), 1, 0.f), InvalidArgument);
}

TEST(Spacing, ACountKeepsItsSurfaceAreaAtAnotherSpacing) {
  EXPECT_EQ(countAtSpacing(300, 0.025, 0.01), 1875u);  // 6.25 times as many points on the same surface
  EXPECT_EQ(countAtSpacing(300, 0.025, 0.05), 75u);
  EXPECT_EQ(countAtSpacing(20, 0.025, 1.0), 1u);       // never below 1 ...
  EXPECT_EQ(countAtSpacing(0, 0.025, 0.01), 0u);       // ... unless it was 0 (a bound that is off)
  EXPECT_EQ(countAtSpacing(50000, 0.025, 1e-12), 1000000000000000u);  // bounded
  EXPECT_EQ(countAtSpacing(300, 0.0, 0.01), 300u);     // no spacing to scale by: as given
  EXPECT_EQ(countAtSpacing(300, 0.025, 0.0), 300u);
}

}  // namespace
}  // namespace rescan::points
