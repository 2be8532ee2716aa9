// Camera fitting: everything in view, axes as documented, cut-away of ceiling and near walls.
#include "render/camera.h"

#include <gtest/gtest.h>

#include "engine/core/error.h"

namespace rescan::render {
namespace {

Aabb room() {
  Aabb b;
  b.extend(Vec3f(-2.f, 0.f, -1.5f));
  b.extend(Vec3f(4.f, 2.6f, 3.5f));
  return b;
}

std::array<Vec3f, 8> cornersOf(const Aabb& b) {
  std::array<Vec3f, 8> c;
  for (int i = 0; i < 8; ++i)
    c[static_cast<std::size_t>(i)] = Vec3f(i & 1 ? b.max.x() : b.min.x(), i & 2 ? b.max.y() : b.min.y(), i & 4 ? b.max.z() : b.min.z());
  return c;
}

TEST(TopDown, WholeRoomInViewWithXRightAndMinusZUp) {
  const Camera cam = topDownCamera(room(), 1280, 960);
  EXPECT_TRUE(cam.orthographic);
  for (const Vec3f& p : cornersOf(room())) {
    const Vec3f s = cam.project(p);
    EXPECT_GE(s.x(), 0.f);
    EXPECT_LE(s.x(), 1280.f);
    EXPECT_GE(s.y(), 0.f);
    EXPECT_LE(s.y(), 960.f);
    EXPECT_GT(s.z(), 0.f);
    EXPECT_LT(s.z(), 1.f);
  }
  const Vec3f c = cam.project(room().center());
  EXPECT_NEAR(c.x(), 640.f, 1e-2f);
  EXPECT_NEAR(c.y(), 480.f, 1e-2f);
  EXPECT_GT(cam.project(Vec3f(1.f, 1.f, 0.f)).x(), cam.project(Vec3f(0.f, 1.f, 0.f)).x());   // +X right
  EXPECT_LT(cam.project(Vec3f(0.f, 1.f, -1.f)).y(), cam.project(Vec3f(0.f, 1.f, 0.f)).y());  // -Z up
  EXPECT_LT(cam.project(Vec3f(0.f, 2.f, 0.f)).z(), cam.project(Vec3f(0.f, 0.f, 0.f)).z());   // higher is nearer
  // The room's longer side (z: 5 m) fills the height less the margin.
  const float span = cam.project(Vec3f(0.f, 0.f, 3.5f)).y() - cam.project(Vec3f(0.f, 0.f, -1.5f)).y();
  EXPECT_NEAR(span, 960.f * (1.f - 2.f * CameraParams{}.margin), 1.f);
  // Ceiling cut: a point near the top is dropped, the furniture kept.
  EXPECT_FALSE(cam.keeps(Vec3f(0.f, 2.55f, 0.f)));
  EXPECT_TRUE(cam.keeps(Vec3f(0.f, 1.0f, 0.f)));
  EXPECT_TRUE(cam.keeps(Vec3f(4.f, 1.0f, 3.5f)));  // walls stay in the top view
}

TEST(ThreeQuarter, CornersInViewAndNearWallsCut) {
  const Camera cam = threeQuarterCamera(room(), 800, 600);
  EXPECT_FALSE(cam.orthographic);
  Aabb shown = room();
  shown.max.y() -= CameraParams{}.ceiling_band;  // the cut-away ceiling band is not fitted
  float xmin = 1e9f, xmax = -1e9f, ymin = 1e9f, ymax = -1e9f;
  for (const Vec3f& p : cornersOf(shown)) {
    const Vec3f s = cam.project(p);
    xmin = std::min(xmin, s.x());
    xmax = std::max(xmax, s.x());
    ymin = std::min(ymin, s.y());
    ymax = std::max(ymax, s.y());
    EXPECT_GT(s.z(), 0.f);
    EXPECT_LT(s.z(), 1.f);
  }
  // Centred, inside the picture, and filling it (less the margin) in one direction.
  EXPECT_GE(xmin, -0.5f);
  EXPECT_LE(xmax, 800.5f);
  EXPECT_GE(ymin, -0.5f);
  EXPECT_LE(ymax, 600.5f);
  EXPECT_NEAR(xmin + xmax, 800.f, 1.f);
  EXPECT_NEAR(ymin + ymax, 600.f, 1.f);
  const float fill = 1.f - 2.f * CameraParams{}.margin;
  EXPECT_TRUE(std::abs((xmax - xmin) - 800.f * fill) < 1.f || std::abs((ymax - ymin) - 600.f * fill) < 1.f)
      << xmin << " " << xmax << " " << ymin << " " << ymax;
  // The eye is above the +x, +z corner (azimuth 45 degrees): that corner is nearer than the opposite one.
  EXPECT_GT(cam.eye.y(), 2.6f);
  EXPECT_LT(cam.project(Vec3f(4.f, 0.f, 3.5f)).z(), cam.project(Vec3f(-2.f, 0.f, -1.5f)).z());
  // Up stays up on screen.
  EXPECT_LT(cam.project(Vec3f(1.f, 2.f, 1.f)).y(), cam.project(Vec3f(1.f, 0.f, 1.f)).y());
  // Near walls (x = 4, z = 3.5) cut; far walls (x = -2, z = -1.5) kept; ceiling cut.
  EXPECT_FALSE(cam.keeps(Vec3f(3.95f, 1.f, 0.f)));
  EXPECT_FALSE(cam.keeps(Vec3f(0.f, 1.f, 3.45f)));
  EXPECT_TRUE(cam.keeps(Vec3f(-1.95f, 1.f, 0.f)));
  EXPECT_TRUE(cam.keeps(Vec3f(0.f, 1.f, -1.45f)));
  EXPECT_FALSE(cam.keeps(Vec3f(0.f, 2.5f, 0.f)));
  CameraParams keep;
  keep.cut_near_walls = false;
  keep.cut_ceiling = false;
  EXPECT_TRUE(threeQuarterCamera(room(), 800, 600, keep).keep_planes.empty());
  const auto kept = keptPoints(cam, std::vector<Vec3f>{Vec3f(3.95f, 1.f, 0.f), Vec3f(0.f, 1.f, 0.f)});
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0], 1u);
}

TEST(Camera, BadArgumentsThrow) {
  EXPECT_THROW(topDownCamera(Aabb{}, 100, 100), InvalidArgument);
  EXPECT_THROW(threeQuarterCamera(room(), 0, 100), InvalidArgument);
  CameraParams p;
  p.fov_y = 0.f;
  EXPECT_THROW(threeQuarterCamera(room(), 100, 100, p), InvalidArgument);
  EXPECT_EQ(parseView("top"), View::kTopDown);
  EXPECT_EQ(parseView("three-quarter"), View::kThreeQuarter);
  EXPECT_THROW(parseView("side"), InvalidArgument);
}

TEST(RobustBounds, IgnoresAFewStrayPoints) {
  std::vector<Vec3f> pts;
  for (int i = 0; i < 10000; ++i) pts.emplace_back(static_cast<float>(i % 100) * 0.01f, 0.5f, static_cast<float>(i / 100) * 0.01f);
  pts.emplace_back(50.f, 50.f, 50.f);
  pts.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);
  const Aabb b = robustBounds(pts, 0.001f);
  EXPECT_LT(b.max.x(), 1.f);
  EXPECT_LT(b.max.y(), 1.f);
  EXPECT_GE(b.min.x(), 0.f);
  EXPECT_TRUE(robustBounds(std::vector<Vec3f>{}).empty());
  const Aabb exact = robustBounds(pts, 0.f);
  EXPECT_FLOAT_EQ(exact.max.x(), 50.f);
}

}  // namespace
}  // namespace rescan::render
