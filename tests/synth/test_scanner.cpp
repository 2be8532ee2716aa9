// The simulated depth camera: noise model, drop-outs, range, occlusion, labels, normals, camera path.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numeric>

#include "engine/points/grid_index.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::synth {
namespace {

constexpr float kDeg = 3.14159265f / 180.f;

TriangleMesh labelled(TriangleMesh m, std::int32_t cls = 1, std::int32_t inst = 0) {
  m.vertices.colors.assign(m.vertices.size(), Rgb{200, 100, 50});
  m.vertices.class_id.assign(m.vertices.size(), cls);
  m.vertices.instance_id.assign(m.vertices.size(), inst);
  return m;
}

double stddev(const std::vector<double>& v, double* mean_out = nullptr) {
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - mean) * (x - mean);
  if (mean_out) *mean_out = mean;
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

TEST(Scanner, AxialNoiseMatchesTheModel) {
  // a flat wall facing the camera (identity pose: looking along +Z) at known depths
  const NoiseParams noise;
  for (float z0 : {0.8f, 2.0f, 3.5f}) {
    const TriangleMesh wall = labelled(fixtures::boxMesh({-10, -10, z0}, {10, 10, z0 + 0.1f}));
    const spatial::RayCaster caster(wall);
    const Frame f = scanFrame(caster, wall, Pose::identity(), CameraParams{}, noise, 7);
    ASSERT_GT(f.points.size(), 250000u);  // 640 x 480 minus ~1% random drop-outs
    EXPECT_NEAR(static_cast<double>(f.dropped) / static_cast<double>(f.rays), noise.random_drop, 0.003);
    std::vector<double> residual;
    for (std::size_t i = 0; i < f.points.size(); ++i) {
      residual.push_back(f.depth[i] - z0);
      EXPECT_NEAR(f.points.positions[i].z(), f.depth[i], 1e-4f);  // the point stays on its pixel's ray at the measured depth
    }
    double mean = 0.0;
    const double sd = stddev(residual, &mean);
    const double sigma = depthSigma(noise, z0);
    EXPECT_NEAR(sd, sigma, 0.2 * sigma) << "depth " << z0;
    EXPECT_NEAR(sd, sigma, 0.02 * sigma) << "depth " << z0;  // much tighter in fact, with 300k samples
    EXPECT_NEAR(mean, 0.0, 0.05 * sigma);
  }
  EXPECT_NEAR(depthSigma(noise, 0.4f), 0.0012f, 1e-7f);
  EXPECT_NEAR(depthSigma(noise, 4.0f), 0.0012f + 0.0019f * 3.6f * 3.6f, 1e-6f);
}

// Fraction of a narrow camera's rays that return from a plane seen at `incidence_deg`.
double returnFraction(float incidence_deg) {
  // plane through (0, 0, 2) with its normal turned `incidence_deg` away from the viewing direction
  Pose tilt;
  tilt.R = Eigen::AngleAxisd(incidence_deg * kDeg, Vec3d::UnitY()).toRotationMatrix();
  tilt.t = Vec3d(0, 0, 2);
  const TriangleMesh plane = labelled(transformed(fixtures::boxMesh({-5, -5, -0.05f}, {5, 5, 0}), tilt));
  const spatial::RayCaster caster(plane);
  CameraParams cam;
  cam.width = cam.height = 100;
  cam.hfov_deg = cam.vfov_deg = 1.f;  // nearly parallel rays: one incidence angle
  const Frame f = scanFrame(caster, plane, Pose::identity(), cam, NoiseParams{}, 3);
  EXPECT_EQ(f.hits, f.rays);
  return static_cast<double>(f.points.size()) / static_cast<double>(f.rays);
}

TEST(Scanner, GrazingAnglesDropOut) {
  EXPECT_NEAR(returnFraction(20.f), 0.99, 0.01);
  EXPECT_NEAR(returnFraction(70.f), 0.99 * (1.0 - 0.25), 0.03);  // quadratic ramp from 60 to 80 degrees
  EXPECT_EQ(returnFraction(82.f), 0.0);                          // always dropped beyond 80 degrees
  EXPECT_EQ(returnFraction(88.f), 0.0);
}

TEST(Scanner, RangeLimitsAndNearOccluders) {
  CameraParams cam;
  cam.width = 64;
  cam.height = 48;
  for (float z : {0.3f, 4.5f}) {
    const TriangleMesh wall = labelled(fixtures::boxMesh({-10, -10, z}, {10, 10, z + 0.1f}));
    const spatial::RayCaster caster(wall);
    EXPECT_EQ(scanFrame(caster, wall, Pose::identity(), cam, NoiseParams{}, 1).points.size(), 0u) << z;
  }
  // a box 0.2 m in front of the camera (too close to measure) still hides the wall behind it
  TriangleMesh m = labelled(fixtures::boxMesh({-10, -10, 2.f}, {10, 10, 2.1f}), 1, 0);
  const TriangleMesh near = labelled(fixtures::boxMesh({-0.05f, -0.05f, 0.2f}, {0.05f, 0.05f, 0.25f}), 29, 1);
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (std::size_t v = 0; v < near.vertices.size(); ++v) m.vertices.appendFrom(near.vertices, v);
  for (const auto& f : near.faces) m.faces.push_back({base + f[0], base + f[1], base + f[2]});
  const spatial::RayCaster caster(m);
  const Frame f = scanFrame(caster, m, Pose::identity(), cam, NoiseParams{}, 1);
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    const Vec3f& p = f.points.positions[i];
    EXPECT_EQ(f.points.instance_id[i], 0);
    EXPECT_FALSE(std::abs(p.x() / p.z()) < 0.04f / 0.25f && std::abs(p.y() / p.z()) < 0.04f / 0.25f) << "seen through the near box";
  }
  EXPECT_LT(f.points.size(), static_cast<std::size_t>(cam.width * cam.height) - 100u);
}

// A furnished room with a bed, a dining table, a cabinet and a bookshelf, scanned without depth noise so
// that visibility alone decides what is seen.
struct RoomScan {
  SyntheticScene scene;
  ScanResult scan;
};

const RoomScan& furnishedRoom() {
  static const RoomScan rs = [] {
    SceneParams p = presetSceneParams(Preset::kPaper, 0);
    p.room.min_width = p.room.max_width = 5.5f;
    p.room.min_depth = p.room.max_depth = 5.f;
    p.room.beds = {1, 1};
    p.room.dining_sets = {1, 1};
    p.room.dining_chairs = {4, 4};
    p.room.cabinets = {1, 1};
    p.room.bookshelves = {1, 1};
    p.room.desks = p.room.boxes = p.room.others = p.room.floor_lamps = {0, 0};
    p.steps = 1;
    RoomScan r;
    r.scene = generateScene(p, 11, "occlusion");
    ScanParams sp = presetScanParams(Preset::kPaper);
    sp.camera.width = 320;
    sp.camera.height = 240;
    sp.spacing = 0.015f;
    sp.fusion_voxel = 0.01f;
    sp.noise.sigma_base = sp.noise.sigma_quad = 0.f;
    sp.noise.random_drop = 0.f;
    r.scan = scanScene(r.scene, 0, sp, 5);
    return r;
  }();
  return rs;
}

const ObjectState* firstOfClass(const SyntheticScene& s, std::int32_t cls) {
  for (const auto& o : s.steps[0].objects)
    if (s.templates[static_cast<std::size_t>(o.template_index)].class_id == cls) return &o;
  return nullptr;
}

// Scan points expressed in the object frame of `o`.
std::vector<std::pair<Vec3f, std::size_t>> inFrameOf(const PointCloud& c, const ObjectState& o) {
  std::vector<std::pair<Vec3f, std::size_t>> out;
  const Pose inv = o.pose.inverse();
  for (std::size_t i = 0; i < c.size(); ++i) out.push_back({inv.apply(c.positions[i]), i});
  return out;
}

TEST(Scanner, NothingUnderTheBed) {
  const RoomScan& r = furnishedRoom();
  const ObjectState* bed = firstOfClass(r.scene, 4);
  ASSERT_NE(bed, nullptr);
  const Aabb& b = r.scene.templates[static_cast<std::size_t>(bed->template_index)].bounds;
  std::size_t under = 0, on_bed = 0;
  for (const auto& [p, i] : inFrameOf(r.scan.cloud, *bed)) {
    on_bed += r.scan.cloud.instance_id[i] == bed->instance;
    if (p.x() > b.min.x() + 0.05f && p.x() < b.max.x() - 0.05f && p.z() > b.min.z() + 0.05f && p.z() < b.max.z() - 0.05f && p.y() < 0.1f) ++under;
  }
  EXPECT_GT(on_bed, 2000u);
  EXPECT_EQ(under, 0u) << "floor under the bed must be hidden";
}

TEST(Scanner, TableUndersideIsNeverSeen) {
  const RoomScan& r = furnishedRoom();
  const ObjectState* table = firstOfClass(r.scene, 7);
  ASSERT_NE(table, nullptr);
  const Template& t = r.scene.templates[static_cast<std::size_t>(table->template_index)];
  const float top = t.support_height;
  std::size_t on_top = 0, underside = 0, floor_below = 0;
  for (const auto& [p, i] : inFrameOf(r.scan.cloud, *table)) {
    const bool interior = std::abs(p.x()) < t.bounds.max.x() - 0.15f && std::abs(p.z()) < t.bounds.max.z() - 0.15f;
    if (!interior) continue;
    if (r.scan.cloud.instance_id[i] == table->instance) {
      on_top += p.y() > top - 0.003f;
      underside += p.y() < top - 0.02f;  // the top slab is at least 3 cm thick: these would be its underside
    }
    floor_below += r.scan.cloud.class_id[i] == 2;
  }
  EXPECT_GT(on_top, 300u);  // the top is seen
  EXPECT_EQ(underside, 0u);
  EXPECT_GT(floor_below, 0u) << "the floor between the legs is visible from the side (as in real scans)";
}

TEST(Scanner, BacksAgainstWallsAreUnseen) {
  const RoomScan& r = furnishedRoom();
  for (std::int32_t cls : {3, 10}) {  // cabinet, bookshelf
    const ObjectState* o = firstOfClass(r.scene, cls);
    ASSERT_NE(o, nullptr) << cls;
    const Template& t = r.scene.templates[static_cast<std::size_t>(o->template_index)];
    std::size_t back = 0, wall_behind = 0, front = 0;
    for (const auto& [p, i] : inFrameOf(r.scan.cloud, *o)) {
      const bool inside_outline = std::abs(p.x()) < t.bounds.max.x() - 0.08f && p.y() > 0.08f && p.y() < t.bounds.max.y() - 0.08f;
      if (!inside_outline) continue;
      if (r.scan.cloud.instance_id[i] == o->instance) {
        back += p.z() < t.bounds.min.z() + 0.003f;
        front += p.z() > 0.f;
      }
      wall_behind += r.scan.cloud.class_id[i] == 1 && p.z() < t.bounds.min.z();
    }
    EXPECT_GT(front, 200u) << t.name;
    EXPECT_EQ(back, 0u) << t.name << ": its back faces the wall";
    EXPECT_EQ(wall_behind, 0u) << t.name << ": the wall behind it is hidden";
  }
}

TEST(Scanner, LabelsColoursAndNormalsComeFromTheSurface) {
  const RoomScan& r = furnishedRoom();
  const PointCloud& c = r.scan.cloud;
  ASSERT_TRUE(c.hasNormals() && c.hasColors() && c.hasClasses() && c.hasInstances() && c.hasRadius());
  c.validate();
  std::map<std::int32_t, std::int32_t> cls;
  for (const auto& o : r.scene.steps[0].objects) cls[o.instance] = r.scene.templates[static_cast<std::size_t>(o.template_index)].class_id;
  std::size_t floor = 0, floor_up = 0, floor_flat = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_TRUE(cls.count(c.instance_id[i]));
    EXPECT_EQ(c.class_id[i], cls[c.instance_id[i]]);
    EXPECT_NEAR(c.normals[i].norm(), 1.f, 1e-3f);
    if (c.class_id[i] == 2) {
      ++floor;
      floor_up += c.normals[i].y() > 0.95f;
      floor_flat += std::abs(c.positions[i].y()) < 1e-3f;  // noise-free: on the floor, except voxels shared with a wall
    }
  }
  EXPECT_GT(floor, 10000u);
  EXPECT_GT(static_cast<double>(floor_up), 0.97 * static_cast<double>(floor));
  EXPECT_GT(static_cast<double>(floor_flat), 0.97 * static_cast<double>(floor));
  // wall normals point into the room
  std::size_t wall = 0, inward = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.class_id[i] != 1) continue;
    ++wall;
    const Vec3f& p = c.positions[i];
    const Vec3f in = std::abs(p.x()) / r.scene.room.width > std::abs(p.z()) / r.scene.room.depth ? Vec3f(-std::copysign(1.f, p.x()), 0, 0)
                                                                                                    : Vec3f(0, 0, -std::copysign(1.f, p.z()));
    inward += c.normals[i].dot(in) > 0.9f;
  }
  EXPECT_GT(static_cast<double>(inward), 0.95 * static_cast<double>(wall));
  // Poisson-disk spacing: no two points closer than the radius (sampled check on a grid)
  points::GridIndex index(c.positions, 0.015f);
  std::vector<points::Neighbor> nb;
  for (std::size_t i = 0; i < c.size(); i += 97) {
    index.radius(c.positions[i], 0.0149f, nb);
    EXPECT_EQ(nb.size(), 1u);
  }
}

TEST(Scanner, CameraPathIsWalkable) {
  const RoomScan& r = furnishedRoom();
  const auto boxes = stepBoxes(r.scene, 0);
  const PathParams pp;
  const auto path = cameraPath(r.scene.room, boxes, pp, 9);
  ASSERT_GE(path.size(), static_cast<std::size_t>(pp.min_frames) / 2);
  double walked = 0.0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Pose& p = path[i];
    EXPECT_GE(p.t.y(), pp.min_height - 1e-6);
    EXPECT_LE(p.t.y(), pp.max_height + 1e-6);
    EXPECT_LT(std::abs(p.t.x()), 0.5 * r.scene.room.width);
    EXPECT_LT(std::abs(p.t.z()), 0.5 * r.scene.room.depth);
    const Vec3d fwd = p.R.col(2);
    EXPECT_LT(fwd.y(), 0.0) << "looking down into the room";
    EXPECT_NEAR(p.R.determinant(), 1.0, 1e-9);
    for (const auto& b : boxes) {
      if (b.y1 <= 0.05f) continue;
      const Eigen::Vector2f d = Eigen::Vector2f(static_cast<float>(p.t.x()), static_cast<float>(p.t.z())) - b.center;
      const Eigen::Vector2f az(-b.axis_x.y(), b.axis_x.x());
      EXPECT_FALSE(std::abs(d.dot(b.axis_x)) < b.half.x() && std::abs(d.dot(az)) < b.half.y()) << "camera inside furniture";
    }
    if (i) walked += path[i].distanceTo(path[i - 1]);
  }
  EXPECT_GT(walked, 4.0);
  // another seed walks another path
  const auto other = cameraPath(r.scene.room, boxes, pp, 10);
  EXPECT_FALSE(other.front().isApprox(path.front(), 1e-3));
}

TEST(Scanner, SameResultOnAnyThreadCount) {
  const SyntheticScene s = generateScene(presetSceneParams(Preset::kTiny, 0), 4);
  ScanParams sp = presetScanParams(Preset::kTiny);
  sp.path.min_frames = 10;
  sp.path.max_frames = 10;
  const ScanResult a = scanScene(s, 1, sp, 8);
  ScanResult b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = scanScene(s, 1, sp, 8);
  }
  EXPECT_EQ(a.cloud.positions, b.cloud.positions);
  EXPECT_EQ(a.cloud.normals, b.cloud.normals);
  EXPECT_EQ(a.cloud.colors, b.cloud.colors);
  EXPECT_EQ(a.cloud.instance_id, b.cloud.instance_id);
  const ScanResult c = scanScene(s, 1, sp, 9);
  EXPECT_NE(a.cloud.positions, c.cloud.positions);
  // parallel and serial frames agree too
  const spatial::RayCaster caster(s.meshes[0]);
  const Frame f1 = scanFrame(caster, s.meshes[0], a.path[0], sp.camera, sp.noise, 3, true);
  const Frame f2 = scanFrame(caster, s.meshes[0], a.path[0], sp.camera, sp.noise, 3, false);
  EXPECT_EQ(f1.points.positions, f2.points.positions);
  EXPECT_EQ(f1.depth, f2.depth);
}

}  // namespace
}  // namespace rescan::synth
