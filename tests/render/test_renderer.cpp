// Offscreen renderer on lavapipe (or any Vulkan device): known geometry, known pixels.
#include "render/renderer.h"

#include <gtest/gtest.h>

#include <memory>

#include "engine/core/error.h"
#include "engine/gpu/context.h"
#include "render/png.h"
#include "tests/support/fixtures.h"
#include "tests/support/gpu_context.h"

namespace rescan::render {
namespace {

class RendererTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ctx_ = gpu::openContext(gpu::DeviceKind::kAuto).release();
    if (ctx_ != nullptr && ctx_->supportsGraphics()) renderer_ = new OffscreenRenderer(*ctx_);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
    delete ctx_;
    ctx_ = nullptr;
  }
  void SetUp() override {
    RESCAN_SKIP_UNLESS_VULKAN(renderer_, "no Vulkan device with graphics");
  }
  static RenderParams flat(int w = 160, int h = 120) {
    RenderParams p;
    p.width = w;
    p.height = h;
    p.shade = false;  // exact colours
    p.background = {0, 0, 0};
    return p;
  }
  static gpu::Context* ctx_;
  static OffscreenRenderer* renderer_;
};
gpu::Context* RendererTest::ctx_ = nullptr;
OffscreenRenderer* RendererTest::renderer_ = nullptr;

CameraParams noCut() {
  CameraParams c;
  c.cut_ceiling = false;
  c.cut_near_walls = false;
  c.margin = 0.f;
  return c;
}

// A top-down camera over [-1, 1] x [-1, 1] in x-z at 160x120: 60 pixels per metre... (aspect 4:3 -> x spans
// [-4/3, 4/3]).
Camera topCamera(int w = 160, int h = 120) {
  Aabb b;
  b.extend(Vec3f(-1.f, 0.f, -1.f));
  b.extend(Vec3f(1.f, 2.f, 1.f));
  return topDownCamera(b, w, h, noCut());
}

TEST_F(RendererTest, BoxMeshCoversItsPixelsWithItsColour) {
  const TriangleMesh box = fixtures::boxMesh(Vec3f(-0.5f, 0.f, -0.5f), Vec3f(0.5f, 1.f, 0.5f));
  const std::vector<Rgb> red(box.vertices.size(), Rgb{230, 20, 10});
  const Camera cam = topCamera();
  const Image im = renderer_->renderMesh(box, red, cam, flat());
  ASSERT_EQ(im.width, 160);
  ASSERT_EQ(im.height, 120);
  EXPECT_EQ(im.at(80, 60), (Rgb{230, 20, 10}));  // centre: the box top
  EXPECT_EQ(im.at(5, 5), (Rgb{0, 0, 0}));         // corner: background
  // The box spans x in [-0.5, 0.5] m = 60 pixels per metre -> columns 50..110.
  EXPECT_EQ(im.at(52, 60), (Rgb{230, 20, 10}));
  EXPECT_EQ(im.at(47, 60), (Rgb{0, 0, 0}));
  EXPECT_EQ(im.at(112, 60), (Rgb{0, 0, 0}));
  // +X is to the right and -Z up the image: a box at +x, -z lands top right.
  const TriangleMesh small = fixtures::boxMesh(Vec3f(0.6f, 0.f, -0.9f), Vec3f(0.9f, 0.5f, -0.6f));
  const Image im2 = renderer_->renderMesh(small, std::vector<Rgb>(small.vertices.size(), Rgb{0, 255, 0}), cam, flat());
  const Vec3f px = cam.project(Vec3f(0.75f, 0.5f, -0.75f));
  EXPECT_GT(px.x(), 80.f);
  EXPECT_LT(px.y(), 60.f);
  EXPECT_EQ(im2.at(static_cast<int>(px.x()), static_cast<int>(px.y())), (Rgb{0, 255, 0}));
}

TEST_F(RendererTest, NearBoxHidesFarBoxWhateverTheDrawOrder) {
  // Seen from above: the tall box (top at y = 1.5) is nearer the camera than the low one (top at 0.5).
  const TriangleMesh tall = fixtures::boxMesh(Vec3f(-0.3f, 0.f, -0.3f), Vec3f(0.3f, 1.5f, 0.3f));
  const TriangleMesh low = fixtures::boxMesh(Vec3f(-0.6f, 0.f, -0.6f), Vec3f(0.6f, 0.5f, 0.6f));
  auto merged = [](const TriangleMesh& a, Rgb ca, const TriangleMesh& b, Rgb cb, std::vector<Rgb>& colors) {
    TriangleMesh m;
    m.vertices = concatenate(a.vertices, b.vertices);
    m.faces = a.faces;
    const auto off = static_cast<std::uint32_t>(a.vertices.size());
    for (auto f : b.faces) m.faces.push_back({f[0] + off, f[1] + off, f[2] + off});
    colors.assign(a.vertices.size(), ca);
    colors.insert(colors.end(), b.vertices.size(), cb);
    return m;
  };
  const Rgb green{0, 200, 0}, red{200, 0, 0};
  std::vector<Rgb> c1, c2;
  const TriangleMesh near_first = merged(tall, green, low, red, c1);
  const TriangleMesh far_first = merged(low, red, tall, green, c2);
  const Camera cam = topCamera();
  const Image a = renderer_->renderMesh(near_first, c1, cam, flat());
  const Image b = renderer_->renderMesh(far_first, c2, cam, flat());
  EXPECT_EQ(a.at(80, 60), green);
  EXPECT_EQ(a.at(80 + 27, 60), red);  // 0.45 m right of centre: only the low box
  EXPECT_EQ(a, b);

  // Same for point clouds: dense squares at two heights, the near one drawn last or first.
  PointCloud hi = fixtures::boxSurface(Vec3f(-0.3f, 1.4f, -0.3f), Vec3f(0.3f, 1.5f, 0.3f), 0.02f);
  PointCloud lo = fixtures::boxSurface(Vec3f(-0.6f, 0.4f, -0.6f), Vec3f(0.6f, 0.5f, 0.6f), 0.02f);
  hi.radius.assign(hi.size(), 0.02f);
  lo.radius.assign(lo.size(), 0.02f);
  hi.normals.clear();
  lo.normals.clear();
  std::vector<Rgb> pc1(hi.size(), green), pc2(lo.size(), red);
  std::vector<Rgb> cols_a = pc1, cols_b = pc2;
  cols_a.insert(cols_a.end(), pc2.begin(), pc2.end());
  cols_b.insert(cols_b.end(), pc1.begin(), pc1.end());
  for (const bool sprites : {true, false}) {
    RenderParams p = flat();
    p.point_sprites = sprites;
    const Image pa = renderer_->renderCloud(concatenate(hi, lo), cols_a, cam, p);
    const Image pb = renderer_->renderCloud(concatenate(lo, hi), cols_b, cam, p);
    EXPECT_EQ(pa.at(80, 60), green) << sprites;
    EXPECT_EQ(pa.at(80 + 27, 60), red) << sprites;
    EXPECT_EQ(pa, pb) << sprites;
  }
}

TEST_F(RendererTest, PointSplatIsARoundDiscOfItsRadius) {
  PointCloud one;
  one.positions = {Vec3f(0.f, 1.f, 0.f)};
  one.radius = {0.25f};  // 60 px per metre -> 15 px radius
  const Rgb blue{10, 20, 250};
  for (const bool sprites : {true, false}) {
    SCOPED_TRACE(sprites ? "point sprites" : "instanced quads");
    RenderParams p = flat();
    p.point_sprites = sprites;
    const Image im = renderer_->renderCloud(one, std::vector<Rgb>{blue}, topCamera(), p);
    EXPECT_EQ(im.at(80, 60), blue);
    EXPECT_EQ(im.at(80 + 12, 60), blue);
    EXPECT_EQ(im.at(80, 60 - 12), blue);
    EXPECT_EQ(im.at(80 + 18, 60), (Rgb{0, 0, 0}));
    EXPECT_EQ(im.at(80 + 11, 60 + 11), (Rgb{0, 0, 0}));  // the square's corner is cut: a disc
    // point_size_scale doubles the disc.
    p.point_size_scale = 2.f;
    const Image big = renderer_->renderCloud(one, std::vector<Rgb>{blue}, topCamera(), p);
    EXPECT_EQ(big.at(80 + 25, 60), blue);
  }
}

TEST_F(RendererTest, SpritesAndQuadsDrawTheSamePicture) {
  const PointCloud room = fixtures::segmentedRoom(0.05f);
  RenderParams p;
  p.width = 320;
  p.height = 240;
  const Camera cam = fitCamera(View::kThreeQuarter, bounds(room), p.width, p.height);
  const auto colors = instanceColors(room);
  p.point_sprites = true;
  const Image a = renderer_->renderCloud(room, colors, cam, p);
  p.point_sprites = false;
  const Image b = renderer_->renderCloud(room, colors, cam, p);
  const auto close = [](Rgb x, Rgb y) { return std::abs(x[0] - y[0]) + std::abs(x[1] - y[1]) + std::abs(x[2] - y[2]) <= 24; };
  std::size_t same = 0, drawn_a = 0, drawn_b = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const Rgb ca = a.at(x, y), cb = b.at(x, y);
      same += close(ca, cb);
      drawn_a += !close(ca, p.background);
      drawn_b += !close(cb, p.background);
    }
  const double pixels = a.width * a.height;
  EXPECT_GT(static_cast<double>(same) / pixels, 0.97);
  // Both drew the room (two blank pictures would also agree): it covers about 37% of this view on lavapipe.
  constexpr double kMinRoomCover = 0.15;
  EXPECT_GT(static_cast<double>(drawn_a) / pixels, kMinRoomCover) << drawn_a << " of " << pixels;
  EXPECT_GT(static_cast<double>(drawn_b) / pixels, kMinRoomCover) << drawn_b << " of " << pixels;
}

TEST_F(RendererTest, SameUidSameColourInTwoPictures) {
  PointCloud a = fixtures::boxSurface(Vec3f(-0.8f, 0.f, -0.2f), Vec3f(-0.4f, 0.5f, 0.2f), 0.03f, 5, 7);
  PointCloud b = fixtures::boxSurface(Vec3f(0.4f, 0.f, -0.2f), Vec3f(0.8f, 0.5f, 0.2f), 0.03f, 5, 7);
  PointCloud other = fixtures::boxSurface(Vec3f(-0.8f, 0.f, -0.2f), Vec3f(-0.4f, 0.5f, 0.2f), 0.03f, 5, 3);
  b = concatenate(other, b);  // uid 3 appears first in the second picture: colours must not depend on order
  a.radius.assign(a.size(), 0.03f);
  b.radius.assign(b.size(), 0.03f);
  const Camera cam = topCamera();
  const Image ia = renderer_->renderCloud(a, instanceColors(a), cam, flat());
  const Image ib = renderer_->renderCloud(b, instanceColors(b), cam, flat());
  const Vec3f pa = cam.project(Vec3f(-0.6f, 0.5f, 0.f)), pb = cam.project(Vec3f(0.6f, 0.5f, 0.f));
  const Rgb ca = ia.at(static_cast<int>(pa.x()), static_cast<int>(pa.y()));
  const Rgb cb = ib.at(static_cast<int>(pb.x()), static_cast<int>(pb.y()));
  EXPECT_EQ(ca, instanceColor(7));
  EXPECT_EQ(ca, cb);
  EXPECT_EQ(ib.at(static_cast<int>(pa.x()), static_cast<int>(pa.y())), instanceColor(3));
}

TEST_F(RendererTest, IdenticalInputGivesIdenticalBytesAndPngRoundTrips) {
  const PointCloud room = fixtures::segmentedRoom(0.05f);
  RenderParams p;  // defaults: shaded, supersampled
  p.width = 320;
  p.height = 240;
  const Camera cam = fitCamera(View::kThreeQuarter, bounds(room), p.width, p.height);
  const auto colors = instanceColors(room);
  const Image a = renderer_->renderCloud(room, colors, cam, p);
  const Image b = renderer_->renderCloud(room, colors, cam, p);
  const Image c = renderCloud(*ctx_, room, colors, cam, p);  // a fresh renderer
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  EXPECT_EQ(encodePng(a), encodePng(c));
  // Not blank: some pixels differ from the background.
  std::size_t painted = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) painted += a.at(x, y) != p.background;
  EXPECT_GT(painted, static_cast<std::size_t>(a.width * a.height / 10));
  const auto dir = fixtures::freshDir();
  writePng(a, dir / "room.png");
  EXPECT_EQ(readPng(dir / "room.png"), a);
}

TEST_F(RendererTest, CutAwayDropsCeilingPoints) {
  // A "ceiling" square over a floor square: from the top the ceiling hides the floor unless cut away.
  PointCloud floor = fixtures::boxSurface(Vec3f(-1.f, 0.f, -1.f), Vec3f(1.f, 0.01f, 1.f), 0.03f);
  PointCloud ceiling = fixtures::boxSurface(Vec3f(-1.f, 2.4f, -1.f), Vec3f(1.f, 2.41f, 1.f), 0.03f);
  floor.normals.clear();
  ceiling.normals.clear();
  PointCloud both = concatenate(floor, ceiling);
  both.radius.assign(both.size(), 0.03f);
  std::vector<Rgb> colors(floor.size(), Rgb{0, 0, 255});
  colors.insert(colors.end(), ceiling.size(), Rgb{255, 0, 0});
  CameraParams cut = noCut();
  cut.cut_ceiling = true;
  const Camera with_cut = topDownCamera(bounds(both), 160, 120, cut);
  const Camera without = topDownCamera(bounds(both), 160, 120, noCut());
  EXPECT_EQ(renderer_->renderCloud(both, colors, with_cut, flat()).at(80, 60), (Rgb{0, 0, 255}));
  EXPECT_EQ(renderer_->renderCloud(both, colors, without, flat()).at(80, 60), (Rgb{255, 0, 0}));
}

TEST_F(RendererTest, BadInputThrowsClearErrors) {
  PointCloud c;
  c.positions = {Vec3f(0.f, 0.f, 0.f), Vec3f(1.f, 0.f, 0.f)};
  const Camera cam = topCamera();
  EXPECT_THROW(renderer_->renderCloud(c, std::vector<Rgb>(3), cam, flat()), InvalidArgument);
  c.positions[1].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(renderer_->renderCloud(c, {}, cam, flat()), InvalidArgument);
  c.positions[1].x() = 1.f;
  RenderParams p = flat();
  p.supersample = 9;
  EXPECT_THROW(renderer_->renderCloud(c, {}, cam, p), InvalidArgument);
  EXPECT_THROW(renderer_->renderCloud(c, {}, topCamera(100, 100), flat()), InvalidArgument);  // aspect mismatch
  // An empty cloud is a valid, empty picture.
  const Image e = renderer_->renderCloud(PointCloud{}, {}, cam, flat());
  EXPECT_EQ(e.at(80, 60), (Rgb{0, 0, 0}));
}

}  // namespace
}  // namespace rescan::render
