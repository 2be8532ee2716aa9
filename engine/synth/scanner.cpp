// Handheld capture: camera loop, per-frame ray casting with the depth-sensor model, voxel fusion,
// Poisson-disk resampling and normal estimation.
#include "engine/synth/scanner.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"

namespace rescan::synth {
namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kDeg = kPi / 180.0;

// Stateless stream of uniforms for one pixel: identical on any thread.
struct PixelRng {
  std::uint64_t s;
  double uniform() {
    s = splitmix64(s);
    return toUnit(s);
  }
  double normal() {
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }
};

// Camera pose from a position, a forward direction and a roll about it (radians).
Pose lookPose(const Vec3d& position, Vec3d forward, double roll) {
  forward.normalize();
  Vec3d right = forward.cross(Vec3d::UnitY());
  if (right.norm() < 1e-6) right = Vec3d::UnitX();
  right.normalize();
  Vec3d down = forward.cross(right);
  const Eigen::AngleAxisd r(roll, forward);
  right = r * right;
  down = r * down;
  Pose p;
  p.R.col(0) = right;
  p.R.col(1) = down;
  p.R.col(2) = forward;
  p.t = position;
  return p;
}

bool blocked(const Eigen::Vector2f& p, std::span<const ObjectBox> boxes, float radius) {
  for (const auto& b : boxes) {
    const Eigen::Vector2f d = p - b.center;
    const Eigen::Vector2f az(-b.axis_x.y(), b.axis_x.x());
    if (std::abs(d.dot(b.axis_x)) < b.half.x() + radius && std::abs(d.dot(az)) < b.half.y() + radius) return true;
  }
  return false;
}

// Open-addressing map from voxel key to fused-point index (insertion order is the output order).
class VoxelMap {
 public:
  explicit VoxelMap(std::size_t expected) { rehash(std::max<std::size_t>(1024, expected * 2)); }
  // Index of `key`, inserting `next` when absent (then `inserted` is set).
  std::uint32_t findOrInsert(std::uint64_t key, std::uint32_t next, bool& inserted) {
    if (2 * (count_ + 1) > keys_.size()) rehash(keys_.size() * 2);
    std::size_t i = slot(key);
    while (keys_[i] != kEmpty) {
      if (keys_[i] == key) {
        inserted = false;
        return vals_[i];
      }
      i = (i + 1) & mask_;
    }
    keys_[i] = key;
    vals_[i] = next;
    ++count_;
    inserted = true;
    return next;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~0ull;
  std::size_t slot(std::uint64_t key) const { return static_cast<std::size_t>(splitmix64(key)) & mask_; }
  void rehash(std::size_t capacity) {
    std::size_t cap = 1;
    while (cap < capacity) cap <<= 1;
    std::vector<std::uint64_t> keys(cap, kEmpty);
    std::vector<std::uint32_t> vals(cap, 0);
    mask_ = cap - 1;
    for (std::size_t j = 0; j < keys_.size(); ++j) {
      if (keys_[j] == kEmpty) continue;
      std::size_t i = slot(keys_[j]);
      while (keys[i] != kEmpty) i = (i + 1) & mask_;
      keys[i] = keys_[j];
      vals[i] = vals_[j];
    }
    keys_ = std::move(keys);
    vals_ = std::move(vals);
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> vals_;
  std::size_t mask_ = 0, count_ = 0;
};

std::uint64_t voxelKey(const Vec3f& p, float inv_voxel) {
  auto c = [&](float v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv_voxel)) + (1ll << 20)) & 0x1FFFFFull; };
  return c(p.x()) | (c(p.y()) << 21) | (c(p.z()) << 42);
}

std::uint8_t byte(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l)); }

}  // namespace

float depthSigma(const NoiseParams& n, float z) { return n.sigma_base + n.sigma_quad * (z - n.sigma_z0) * (z - n.sigma_z0); }

std::vector<Pose> cameraPath(const Room& room, std::span<const ObjectBox> obstacles, const PathParams& pp, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<ObjectBox> boxes;
  for (const auto& b : obstacles)
    if (b.y1 > 0.05f && b.y0 < 2.0f) boxes.push_back(b);  // the floor slab and things high on walls do not block
  // A closed walk along the walls (a rounded rectangle, superellipse of exponent 4, a varying distance
  // from the walls) while the camera turns round and round: every stretch of the walk looks at the nearby
  // walls, along the room and into its middle, so each step sees the whole room, like a real full-room scan.
  const double cx = rng.uniform(-0.04, 0.04) * room.width, cz = rng.uniform(-0.04, 0.04) * room.depth;
  const double inset = rng.uniform(pp.inset_min, pp.inset_max);
  const double a = std::max(0.3, 0.5 * room.width - std::min(inset, 0.3 * room.width));
  const double b = std::max(0.3, 0.5 * room.depth - std::min(inset, 0.3 * room.depth));
  auto loopPoint = [&](double th) {
    const double c = std::cos(th), s = std::sin(th);
    return Eigen::Vector2d(cx + a * std::copysign(std::sqrt(std::abs(c)), c), cz + b * std::copysign(std::sqrt(std::abs(s)), s));
  };
  double perimeter = 0.0;
  for (int i = 0; i < 256; ++i) perimeter += (loopPoint(2 * kPi * (i + 1) / 256) - loopPoint(2 * kPi * i / 256)).norm();
  const double loops = rng.uniform(1.03, 1.12);  // a little more than once around: the walk closes
  const double speed = rng.uniform(0.85, 1.15);   // frames per metre vary with the walker
  const int frames = std::clamp(static_cast<int>(std::lround(perimeter * loops * pp.frames_per_metre * speed)), pp.min_frames, pp.max_frames);
  const double theta0 = rng.uniform(0.0, 2 * kPi), dir = rng.uniform() < 0.5 ? -1.0 : 1.0;
  const double spin = rng.uniform() < 0.5 ? -1.0 : 1.0;  // the camera turns either way
  const double turns = static_cast<double>(frames) / (pp.frames_per_turn * rng.uniform(0.9, 1.1));
  const double psi0 = rng.uniform(0.0, 2 * kPi);
  const double h0 = rng.uniform(pp.min_height + 0.1, pp.max_height - 0.1);
  const double tilt = rng.uniform(-4.0, 4.0) * kDeg;  // this walker holds the camera a little higher or lower
  double ph[6];
  for (double& p : ph) p = rng.uniform(0.0, 2 * kPi);
  const double pace = rng.uniform(0.0, 0.6);  // walking speed varies along the loop
  std::vector<Pose> path;
  const float lim_x = 0.5f * room.width - pp.body_radius, lim_z = 0.5f * room.depth - pp.body_radius;
  for (int i = 0; i < frames; ++i) {
    const double u = static_cast<double>(i) / frames;
    const double walked = u + pace * std::sin(2 * kPi * 2 * u + ph[5]) / (2 * kPi * 2);  // monotone: pace < 1
    const double th = theta0 + dir * 2 * kPi * loops * walked;
    // a smooth wobble (two low frequencies) plus a little per-frame shake
    const double wx = pp.jitter * (std::sin(2 * kPi * 3 * u + ph[0]) + 0.3 * rng.normal());
    const double wz = pp.jitter * (std::sin(2 * kPi * 4 * u + ph[1]) + 0.3 * rng.normal());
    const Eigen::Vector2d lp = loopPoint(th);
    Eigen::Vector2f p(static_cast<float>(lp.x() + wx), static_cast<float>(lp.y() + wz));
    // the nearest spot (rings of growing radius) where the person is clear of the furniture
    bool found = false;
    for (int ring = 0; ring <= 15 && !found; ++ring) {
      const int dirs = ring == 0 ? 1 : 16;
      for (int k = 0; k < dirs && !found; ++k) {
        const float ang = 2.f * static_cast<float>(kPi) * static_cast<float>(k) / static_cast<float>(dirs);
        const Eigen::Vector2f q = p + 0.1f * static_cast<float>(ring) * Eigen::Vector2f(std::cos(ang), std::sin(ang));
        if (std::abs(q.x()) > lim_x || std::abs(q.y()) > lim_z || blocked(q, boxes, pp.body_radius)) continue;
        p = q;
        found = true;
      }
    }
    if (!found) continue;
    const double h = std::clamp(h0 + 0.08 * std::sin(2 * kPi * 2 * u + ph[2]) + 0.01 * rng.normal(), double(pp.min_height), double(pp.max_height));
    // heading: full turns, a little uneven; pitch from the distance to the wall looked at (near wall: at
    // it, far: down into the room), alternately higher and lower from one turn to the next
    const double heading = psi0 + spin * (2 * kPi * turns * u + 0.25 * std::sin(2 * kPi * 1.3 * turns * u + ph[3])) + 0.04 * rng.normal();
    const double hx = std::cos(heading), hz = std::sin(heading);
    double wall = 1e9;
    if (std::abs(hx) > 1e-9) wall = std::min(wall, (std::copysign(0.5 * room.width, hx) - p.x()) / hx);
    if (std::abs(hz) > 1e-9) wall = std::min(wall, (std::copysign(0.5 * room.depth, hz) - p.y()) / hz);
    const double far = std::clamp((wall - 1.0) / 2.5, 0.0, 1.0);
    const double far_s = far * far * (3 - 2 * far);
    double pitch = (pp.pitch_wall_deg + (pp.pitch_centre_deg - pp.pitch_wall_deg) * far_s) * kDeg + tilt;
    pitch += pp.pitch_swing_deg * kDeg * std::sin(kPi * turns * u + ph[4]) + 0.03 * rng.normal();
    pitch = std::clamp(pitch, -80.0 * kDeg, -3.0 * kDeg);
    const Vec3d fwd(std::cos(pitch) * hx, std::sin(pitch), std::cos(pitch) * hz);
    path.push_back(lookPose(Vec3d(p.x(), h, p.y()), fwd, 2.0 * kDeg * rng.normal()));
  }
  return path;
}

namespace {

// One valid depth return of a frame.
struct Return {
  Vec3f p;        // measured (noisy) point
  Vec3f surface;  // the true surface point it measures (its pixel's ray hit)
  float depth;    // measured depth z
  float weight;   // 1 / sigma(z)^2: the fusion weight
  Rgb color;
  std::int32_t cls, inst;
};

struct FrameStats {
  std::size_t rays = 0, hits = 0, out_of_range = 0, dropped = 0;
  void add(const FrameStats& o) {
    rays += o.rays;
    hits += o.hits;
    out_of_range += o.out_of_range;
    dropped += o.dropped;
  }
};

void checkFrameInputs(const TriangleMesh& mesh, const CameraParams& cam) {
  if (cam.width <= 0 || cam.height <= 0 || !(cam.hfov_deg > 0.f && cam.hfov_deg < 180.f) || !(cam.vfov_deg > 0.f && cam.vfov_deg < 180.f))
    throw InvalidArgument("scanFrame: camera needs a positive size and fields of view in (0, 180) degrees");
  if (!(cam.min_range >= 0.f && cam.max_range > cam.min_range)) throw InvalidArgument("scanFrame: needs 0 <= min_range < max_range");
  if (!mesh.vertices.hasClasses() || !mesh.vertices.hasInstances() || !mesh.vertices.hasColors())
    throw InvalidArgument("scanFrame: the mesh needs vertex colours, classes and instances (see stepMesh)");
}

// Casts rows [row_begin, row_end) of one frame in tiles (buffers reused: no large allocation per frame)
// and appends the returns to `out` in pixel order. Pixel i = v * width + u draws its randomness from
// hashIndex(seed, i) only, so any split into row ranges gives the same returns.
FrameStats castRows(const spatial::RayCaster& caster, const TriangleMesh& mesh, const Pose& camera, const CameraParams& cam,
                    const NoiseParams& noise, std::uint64_t seed, std::size_t row_begin, std::size_t row_end, std::vector<Return>& out) {
  const std::size_t w = static_cast<std::size_t>(cam.width);
  const float fx = 0.5f * cam.width / std::tan(0.5f * cam.hfov_deg * static_cast<float>(kDeg));
  const float fy = 0.5f * cam.height / std::tan(0.5f * cam.vfov_deg * static_cast<float>(kDeg));
  const Vec3f origin = camera.t.cast<float>();
  const Eigen::Matrix3f R = camera.R.cast<float>();
  const float cos_all = std::cos(noise.drop_all_deg * static_cast<float>(kDeg));
  const float span = std::max(1e-3f, noise.drop_all_deg - noise.drop_begin_deg);
  constexpr std::size_t kTileRows = 8;
  thread_local std::vector<spatial::Ray> rays;
  thread_local std::vector<spatial::RayHit> hits;
  FrameStats st;
  st.rays = w * (row_end - row_begin);
  for (std::size_t v0 = row_begin; v0 < row_end; v0 += kTileRows) {
    const std::size_t rows = std::min(kTileRows, row_end - v0);
    rays.resize(rows * w);
    hits.resize(rows * w);
    for (std::size_t v = v0; v < v0 + rows; ++v)
      for (std::size_t u = 0; u < w; ++u) {
        // camera-frame direction with z = 1, so the ray parameter is the depth z
        const Vec3f d((static_cast<float>(u) + 0.5f - 0.5f * cam.width) / fx, (static_cast<float>(v) + 0.5f - 0.5f * cam.height) / fy, 1.f);
        rays[(v - v0) * w + u] = {origin, R * d, 0.f, cam.max_range};
      }
    caster.cast(rays, hits, false);
    for (std::size_t j = 0; j < rows * w; ++j) {
      const spatial::RayHit& hit = hits[j];
      if (!hit.hit()) continue;
      ++st.hits;
      const float z = hit.t;
      if (z < cam.min_range || z > cam.max_range) {
        ++st.out_of_range;
        continue;
      }
      PixelRng r{hashIndex(seed, v0 * w + j)};
      const Vec3f& dir = rays[j].direction;
      const float c = std::abs(hit.normal.dot(dir)) / dir.norm();
      bool drop = c < cos_all || r.uniform() < noise.random_drop;
      if (!drop) {
        const float x = (std::acos(std::min(1.f, c)) / static_cast<float>(kDeg) - noise.drop_begin_deg) / span;
        drop = x > 0.f && r.uniform() < x * x;
      }
      if (drop) {
        ++st.dropped;
        continue;
      }
      const float zm = z + depthSigma(noise, z) * static_cast<float>(r.normal());  // axial noise along the ray
      const std::uint32_t vtx = mesh.faces[hit.face][0];
      const Rgb base = mesh.vertices.colors[vtx];
      // colour variation: a sum of two uniforms per channel (triangular, standard deviation color_sigma)
      Rgb col;
      for (std::size_t k = 0; k < 3; ++k) col[k] = byte(base[k] + noise.color_sigma * 2.449 * (r.uniform() + r.uniform() - 1.0));
      const float rel = 1e-3f / std::max(depthSigma(noise, z), 1e-4f);  // weight in units of (1 mm / sigma)^2
      out.push_back({origin + dir * zm, origin + dir * z, zm, rel * rel, col, mesh.vertices.class_id[vtx], mesh.vertices.instance_id[vtx]});
    }
  }
  return st;
}

}  // namespace

Frame scanFrame(const spatial::RayCaster& caster, const TriangleMesh& mesh, const Pose& camera, const CameraParams& cam,
                const NoiseParams& noise, std::uint64_t seed, bool parallel) {
  checkFrameInputs(mesh, cam);
  const std::size_t h = static_cast<std::size_t>(cam.height);
  const std::size_t bands = parallel ? std::min<std::size_t>(8, h) : 1;
  std::vector<std::vector<Return>> parts(bands);
  std::vector<FrameStats> stats(bands);
  tbb::parallel_for(std::size_t{0}, bands, [&](std::size_t b) {
    stats[b] = castRows(caster, mesh, camera, cam, noise, seed, b * h / bands, (b + 1) * h / bands, parts[b]);
  });
  Frame f;
  FrameStats st;
  for (const auto& s : stats) st.add(s);
  f.rays = st.rays;
  f.hits = st.hits;
  f.out_of_range = st.out_of_range;
  f.dropped = st.dropped;
  for (const auto& part : parts)  // bands joined in row order
    for (const Return& r : part) {
      f.points.positions.push_back(r.p);
      f.points.colors.push_back(r.color);
      f.points.class_id.push_back(r.cls);
      f.points.instance_id.push_back(r.inst);
      f.depth.push_back(r.depth);
    }
  return f;
}

ScanResult scanMesh(const TriangleMesh& mesh, std::span<const Pose> path, const ScanParams& params, std::uint64_t seed) {
  if (!(params.spacing > 0.f) || !(params.fusion_voxel > 0.f)) throw InvalidArgument("scanMesh: spacing and fusion_voxel must be > 0");
  checkFrameInputs(mesh, params.camera);
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  auto ms = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  const spatial::RayCaster caster(mesh);
  ScanResult out;
  out.path.assign(path.begin(), path.end());

  // Fusion, as a TSDF reconstruction does it: every measurement of a surface patch (the voxel of the true
  // surface point, so noise does not scatter it into other voxels) is averaged with weight 1 / sigma(z)^2,
  // so near views dominate and a patch seen only from afar keeps its larger noise.
  // Fused voxels are kept in order of first return.
  std::vector<Vec3f> sum;
  std::vector<float> count;  // sum of weights
  PointCloud first;  // colour and labels of each voxel's first return
  std::vector<std::uint32_t> seen_from;  // index of the frame that first saw each voxel
  // about one surface voxel per seven rays in a furnished room: sized once, so the map rarely grows
  const std::size_t expected = path.size() * static_cast<std::size_t>(params.camera.width) * static_cast<std::size_t>(params.camera.height) / 6;
  VoxelMap map(expected);
  sum.reserve(expected);
  count.reserve(expected);
  seen_from.reserve(expected);
  const float inv_voxel = 1.f / params.fusion_voxel;

  const std::size_t batch = static_cast<std::size_t>(std::max(1, params.batch_frames));
  std::vector<std::vector<Return>> frames(batch);  // reused across batches
  for (std::size_t b0 = 0; b0 < path.size(); b0 += batch) {
    const std::size_t n = std::min(batch, path.size() - b0);
    std::vector<FrameStats> stats(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t j = r.begin(); j != r.end(); ++j) {
        frames[j].clear();
        stats[j] = castRows(caster, mesh, path[b0 + j], params.camera, params.noise, hashIndex(seed, b0 + j), 0,
                            static_cast<std::size_t>(params.camera.height), frames[j]);
      }
    });
    for (std::size_t j = 0; j < n; ++j) {  // merge in frame order: deterministic
      out.rays += stats[j].rays;
      out.returns += frames[j].size();
      const auto cam_index = static_cast<std::uint32_t>(b0 + j);
      for (const Return& ret : frames[j]) {
        bool inserted = false;
        const std::uint32_t idx = map.findOrInsert(voxelKey(ret.surface, inv_voxel), static_cast<std::uint32_t>(sum.size()), inserted);
        if (inserted) {
          sum.push_back(ret.p * ret.weight);
          count.push_back(ret.weight);
          first.colors.push_back(ret.color);
          first.class_id.push_back(ret.cls);
          first.instance_id.push_back(ret.inst);
          seen_from.push_back(cam_index);
        } else {
          sum[idx] += ret.p * ret.weight;
          count[idx] += ret.weight;
        }
      }
    }
    log::debug("synth: frames ", b0 + n, "/", path.size(), ", ", sum.size(), " voxels");
  }
  out.fused_voxels = sum.size();
  first.positions.resize(sum.size());
  for (std::size_t i = 0; i < sum.size(); ++i) first.positions[i] = sum[i] / count[i];
  const auto t_fused = Clock::now();

  const std::vector<std::uint32_t> keep = points::poissonDiskIndices(first, {params.spacing, seed});
  out.cloud = subset(first, keep);
  out.cloud.radius.assign(out.cloud.size(), params.spacing);
  const auto t_poisson = Clock::now();
  if (params.estimate_normals && !out.cloud.empty()) {
    Vec3f centre = Vec3f::Zero();
    for (const auto& p : path) centre += p.t.cast<float>();
    if (!path.empty()) centre /= static_cast<float>(path.size());
    points::NormalParams np;
    np.k = static_cast<std::size_t>(std::max(3, params.normal_neighbours));
    np.max_radius = std::max(0.03f, 5.f * params.spacing);
    np.viewpoint = centre;
    points::estimateNormals(out.cloud, np);
    // a real pipeline knows which camera saw a point: turn each normal towards it
    for (std::size_t i = 0; i < out.cloud.size(); ++i) {
      const Vec3f cam = path[seen_from[keep[i]]].t.cast<float>();
      if (out.cloud.normals[i].dot(cam - out.cloud.positions[i]) < 0.f) out.cloud.normals[i] = -out.cloud.normals[i];
    }
  }
  log::debug("synth: scan of ", path.size(), " frames: ray casting and fusion ", ms(t_start, t_fused), " ms (", out.rays, " rays, ",
             out.fused_voxels, " voxels), Poisson disk ", ms(t_fused, t_poisson), " ms, normals ", ms(t_poisson, Clock::now()), " ms, ",
             out.cloud.size(), " points");
  return out;
}

namespace {

// Leaves out the points of a region: a wedge around a point near the middle of the room, or a disc around
// a random point of the floor plan; its size is the quantile of the points' key that leaves out exactly
// `missing`. Both places are drawn in the room's bounds, never as a point index, so that the same room
// scanned at another spacing misses the same region.
void missRegion(PointCloud& cloud, double missing, bool wedge, double angle0, Rng& rng) {
  const std::size_t n = cloud.size();
  const Aabb box = boundsOf(cloud.positions);
  const Vec3f mid = box.center();
  const Vec3f apex(static_cast<float>(mid.x() + rng.uniform(-0.25, 0.25) * box.size().x()), 0.f,
                   static_cast<float>(mid.z() + rng.uniform(-0.25, 0.25) * box.size().z()));
  const Vec3f centre(static_cast<float>(box.min.x() + rng.uniform() * box.size().x()), 0.f,
                     static_cast<float>(box.min.z() + rng.uniform() * box.size().z()));
  std::vector<double> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f& p = cloud.positions[i];
    if (wedge) {
      double a = std::atan2(static_cast<double>(p.z() - apex.z()), static_cast<double>(p.x() - apex.x())) - angle0;
      a = std::fmod(a + 4 * kPi, 2 * kPi);
      key[i] = a;
    } else {
      key[i] = std::hypot(static_cast<double>(p.x() - centre.x()), static_cast<double>(p.z() - centre.z()));
    }
  }
  std::vector<double> sorted = key;
  const auto cut = static_cast<std::size_t>(missing * static_cast<double>(n));
  if (cut == 0) return;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(cut - 1), sorted.end());
  const double threshold = sorted[cut - 1];
  std::vector<std::uint32_t> keep;
  keep.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (key[i] > threshold) keep.push_back(static_cast<std::uint32_t>(i));
  cloud = subset(cloud, keep);
}

// Until the unannotated share (class 0, no instance) reaches one drawn in [unannotated_min, max]: the wall
// and floor points nearest to a random one of them, a patch at a time, lose their labels.
void unannotatePatches(PointCloud& cloud, const ScanVariationParams& v, std::uint64_t seed) {
  Rng rng(seed);
  const double target = rng.uniform(v.unannotated_min, v.unannotated_max);
  const std::size_t n = cloud.size();
  std::size_t have = 0;
  std::vector<std::uint32_t> structure;  // walls and floor
  for (std::size_t i = 0; i < n; ++i) {
    have += cloud.class_id[i] == 0 && cloud.instance_id[i] == kNoInstance;
    if (cloud.class_id[i] == 1 || cloud.class_id[i] == 2) structure.push_back(static_cast<std::uint32_t>(i));
  }
  auto need = static_cast<std::ptrdiff_t>(std::llround(target * static_cast<double>(n))) - static_cast<std::ptrdiff_t>(have);
  Aabb structure_box;
  for (const std::uint32_t i : structure) structure_box.extend(cloud.positions[i]);
  std::vector<double> d2(structure.size());
  while (need > 0 && !structure.empty()) {
    // a patch of 0.4-1.2 % of the scan (a few square metres at mesh-vertex density), the last one smaller
    const auto size = std::min<std::ptrdiff_t>(
        {need, static_cast<std::ptrdiff_t>(structure.size()), std::max<std::ptrdiff_t>(1, static_cast<std::ptrdiff_t>(rng.uniform(0.004, 0.012) * static_cast<double>(n)))});
    // around a random place in the structure's bounds (not a random point: the same room at another
    // spacing loses the same patches)
    const Vec3f c = structure_box.min + Vec3f(static_cast<float>(rng.uniform()), static_cast<float>(rng.uniform()),
                                              static_cast<float>(rng.uniform())).cwiseProduct(structure_box.size());
    std::vector<std::size_t> order(structure.size());
    for (std::size_t j = 0; j < structure.size(); ++j) {
      order[j] = j;
      d2[j] = static_cast<double>((cloud.positions[structure[j]] - c).squaredNorm());
    }
    std::nth_element(order.begin(), order.begin() + (size - 1), order.end(),
                     [&](std::size_t x, std::size_t y) { return d2[x] != d2[y] ? d2[x] < d2[y] : structure[x] < structure[y]; });
    std::vector<char> taken(structure.size(), 0);
    for (std::ptrdiff_t j = 0; j < size; ++j) {
      const std::uint32_t i = structure[order[static_cast<std::size_t>(j)]];
      cloud.class_id[i] = 0;
      cloud.instance_id[i] = kNoInstance;
      taken[order[static_cast<std::size_t>(j)]] = 1;
    }
    std::vector<std::uint32_t> rest;
    rest.reserve(structure.size() - static_cast<std::size_t>(size));
    for (std::size_t j = 0; j < structure.size(); ++j)
      if (!taken[j]) rest.push_back(structure[j]);
    structure = std::move(rest);
    d2.resize(structure.size());
    need -= size;
  }
}

}  // namespace

void varyScan(PointCloud& cloud, const ScanVariationParams& v, int k, std::uint64_t seed) {
  if (!(v.noise_min >= 0.f && v.noise_min <= v.noise_max) || !(v.color_gain >= 0.f && v.color_gain < 1.f) ||
      !(v.missing_min >= 0.f && v.missing_min <= v.missing_max && v.missing_max < 1.f))
    throw InvalidArgument("varyScan: needs 0 <= noise_min <= noise_max, 0 <= color_gain < 1, 0 <= missing_min <= missing_max < 1");
  if (!(v.unannotated_min >= 0.f && v.unannotated_min <= v.unannotated_max && v.unannotated_max < 1.f))
    throw InvalidArgument("varyScan: needs 0 <= unannotated_min <= unannotated_max < 1");
  Rng rng(seed);
  const double sigma = rng.uniform(v.noise_min, v.noise_max);
  double gain[3];
  for (double& g : gain) g = rng.uniform(1.0 - v.color_gain, 1.0 + v.color_gain);
  const double missing = rng.uniform(v.missing_min, v.missing_max);
  const bool wedge = rng.uniform() < 0.5;
  const double angle0 = rng.uniform(0.0, 2 * kPi);
  const std::size_t n = cloud.size();
  if (v.noise_max > 0.f)
    for (std::size_t i = 0; i < n; ++i) {
      PixelRng r{hashIndex(seed, i)};
      cloud.positions[i] += Vec3f(static_cast<float>(sigma * r.normal()), static_cast<float>(sigma * r.normal()), static_cast<float>(sigma * r.normal()));
    }
  if (v.color_gain > 0.f && cloud.hasColors())
    for (auto& c : cloud.colors)
      for (std::size_t ch = 0; ch < 3; ++ch) c[ch] = byte(c[ch] * gain[ch]);
  double miss = k >= 1 ? missing : 0.0;
  if (v.points_max > 0 && n > 0) {
    const double nd = static_cast<double>(n);
    const double lo = 1.0 - static_cast<double>(v.points_max) / nd, hi = 1.0 - static_cast<double>(v.points_min) / nd;
    if (k >= 1) miss = std::clamp(std::clamp(miss, lo, std::max(lo, hi)), static_cast<double>(v.missing_min), static_cast<double>(v.missing_max));
    else if (lo > 0.0) miss = std::min(lo, static_cast<double>(v.missing_max));
  }
  if (v.missing_max > 0.f && miss > 0.0 && n > 0) missRegion(cloud, miss, wedge, angle0, rng);
  if (v.unannotated_max > 0.f && cloud.hasClasses() && cloud.hasInstances()) unannotatePatches(cloud, v, hashIndex(seed, 0x0A770000));
}

ScanResult scanScene(const SyntheticScene& scene, int k, const ScanParams& params, std::uint64_t seed) {
  if (k < 0 || k >= static_cast<int>(scene.steps.size())) throw InvalidArgument("scanScene: no step " + std::to_string(k));
  const std::vector<ObjectBox> boxes = stepBoxes(scene, k);
  const auto uk = static_cast<std::uint64_t>(k);
  const TriangleMesh built = uk < scene.meshes.size() ? TriangleMesh{} : stepMesh(scene, k);  // a scene built by hand
  const TriangleMesh& mesh = uk < scene.meshes.size() ? scene.meshes[uk] : built;
  const std::vector<Pose> path = cameraPath(scene.room, boxes, params.path, hashIndex(seed, 0xCA3E7A00 + uk));
  ScanResult out = scanMesh(mesh, path, params, hashIndex(seed, 0x5CA40000 + uk));
  // A walk that saw too little of the room for the wanted points (points_min, before the missing region)
  // is walked again on another path, as an operator would; the fullest capture is kept.
  const ScanVariationParams& v = params.variation;
  const double want = static_cast<double>(v.points_min) / (1.0 - static_cast<double>(v.missing_min));
  for (std::uint64_t retry = 1; v.points_min > 0 && retry <= 3 && static_cast<double>(out.cloud.size()) < want; ++retry) {
    const std::vector<Pose> again = cameraPath(scene.room, boxes, params.path, hashIndex(seed, 0xCA3E7A00 + uk + (retry << 32)));
    ScanResult r = scanMesh(mesh, again, params, hashIndex(seed, 0x5CA40000 + uk + (retry << 32)));
    if (r.cloud.size() > out.cloud.size()) out = std::move(r);
  }
  if (params.variation.enabled()) varyScan(out.cloud, params.variation, k, hashIndex(seed, 0x7A41A000 + uk));
  return out;
}

}  // namespace rescan::synth
