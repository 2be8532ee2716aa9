#pragma once
// Simulated handheld RGBD capture (Embree ray casting through spatial::RayCaster) and frame fusion.
//
// Camera frame: +Z forward (optical axis), +X right, +Y down (OpenCV); a camera pose maps camera -> scan
// frame. Depth z is the distance along the optical axis. Per hit: z outside [min_range, max_range] is
// invalid (closer surfaces still occlude); incidence angles above drop_all_deg always drop, between
// drop_begin_deg and drop_all_deg with a probability rising quadratically to 1; a small random fraction
// drops anyway; the depth gets axial Gaussian noise sigma(z) = sigma_base + sigma_quad (z - sigma_z0)^2
// metres and the point stays on its pixel's ray. Labels and colour come from the hit triangle
// (its first vertex) with a slight per-point colour variation.
// Randomness is drawn from hashIndex(seed, frame, pixel), so results do not depend on thread count.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/spatial/ray_caster.h"
#include "engine/synth/scene.h"

namespace rescan::synth {

struct CameraParams {
  int width = 640, height = 480;          // pixels
  float hfov_deg = 58.f, vfov_deg = 45.f; // full field of view, degrees
  float min_range = 0.4f, max_range = 4.f;// metres of depth z
};

struct NoiseParams {
  float sigma_base = 0.0012f;   // metres
  float sigma_quad = 0.0019f;   // metres per m^2
  float sigma_z0 = 0.4f;        // metres
  float drop_begin_deg = 60.f;  // incidence angle where grazing drop-outs begin
  float drop_all_deg = 80.f;    // beyond this every return drops
  float random_drop = 0.01f;    // fraction of returns lost anyway
  float color_sigma = 4.f;      // per-point colour variation, 0..255 units
};

struct PathParams {
  float frames_per_metre = 6.f;              // frames per metre of walked loop (about, the pace varies)
  float frames_per_turn = 10.f;              // frames per full turn of the camera (hfov 58: about 36 degrees apart)
  int min_frames = 40, max_frames = 200;
  float min_height = 1.2f, max_height = 1.7f;// camera height, metres
  float inset_min = 0.9f, inset_max = 1.4f;  // distance of the loop from the walls, metres (at most 0.3 x the room)
  float pitch_wall_deg = -10.f;              // pitch when looking at a wall about a metre away
  float pitch_centre_deg = -38.f;            // pitch when looking across the room (the wall 3.5 m or more away)
  float pitch_swing_deg = 8.f;               // the pitch alternates this much higher and lower between turns
  float jitter = 0.08f;                      // metres of wobble around the loop
  float body_radius = 0.25f;                 // metres kept free around the camera (the person)
};

// How one scan of a sequence differs from the others, as real rescans do (off by default; the
// cluttered presets turn it on). Drawn per scan from its own stream, after the capture.
struct ScanVariationParams {
  float noise_min = 0.f, noise_max = 0.f;      // metres: every point moves by isotropic Gaussian noise of a
                                               // standard deviation drawn per scan in [min, max]
  float color_gain = 0.f;                      // each colour channel scaled by a gain drawn in [1 - g, 1 + g]
  float missing_min = 0.f, missing_max = 0.f;  // share of the points a rescan (step k >= 1) misses: a wedge
                                               // seen from a point in the room, or a disc on the floor plan
  std::size_t points_min = 0, points_max = 0;  // when points_max > 0, the missing share is moved (within
                                               // [missing_min, missing_max]) towards leaving this many points;
                                               // a first scan (k = 0) with more than points_max misses a region too;
                                               // scanScene walks again (up to 3 other paths) when a capture has
                                               // under points_min / (1 - missing_min)
  float unannotated_min = 0.f, unannotated_max = 0.f;  // share of the points without annotation (class 0,
                                               // no instance) a scan has at least, drawn per scan: when the
                                               // unannotated objects give less, patches of wall and floor
                                               // are left unannotated too, as annotators skip bits of them
  bool enabled() const { return noise_max > 0.f || color_gain > 0.f || missing_max > 0.f || unannotated_max > 0.f; }
};

// Applies `params` to a fused scan of step k (k >= 1 for the missing region), randomness from `seed`.
// Points keep their order (the missing ones removed); normals are kept, and labels but for the wall and
// floor patches left unannotated.
void varyScan(PointCloud& cloud, const ScanVariationParams& params, int k, std::uint64_t seed);

struct ScanParams {
  CameraParams camera;
  NoiseParams noise;
  PathParams path;
  float spacing = 0.01f;       // Poisson-disk radius of the fused cloud, metres
  float fusion_voxel = 0.007f; // frames are averaged per voxel of this size before Poisson sampling, metres
  bool estimate_normals = true;
  int normal_neighbours = 12;  // k of the PCA normal estimate (radius 5 x spacing)
  int batch_frames = 8;        // frames ray-cast together (memory bound); results do not depend on it
  ScanVariationParams variation;  // applied by scanScene
};

// Standard deviation of the axial depth noise at depth z (metres).
float depthSigma(const NoiseParams& noise, float z);

// A closed walk around the room along its walls at `path` heights, the camera turning full circles as it
// goes (the nearby walls, along the room and into its middle: the whole room every time), clear of `obstacles`
// (boxes at floor level; the floor slab itself is ignored). Frames whose position cannot be freed are skipped.
std::vector<Pose> cameraPath(const Room& room, std::span<const ObjectBox> obstacles, const PathParams& path, std::uint64_t seed);

struct Frame {
  PointCloud points;          // positions, colors, class_id, instance_id
  std::vector<float> depth;   // measured depth z per point, metres
  std::size_t rays = 0, hits = 0, out_of_range = 0, dropped = 0;
};

// One depth frame of `mesh` (labelled, as from stepMesh) seen by `camera`. `caster` must be built from `mesh`.
Frame scanFrame(const spatial::RayCaster& caster, const TriangleMesh& mesh, const Pose& camera, const CameraParams& cam,
                const NoiseParams& noise, std::uint64_t seed, bool parallel = true);

struct ScanResult {
  PointCloud cloud;           // fused: positions, normals (estimated), colors, radius, class_id, instance_id
  std::vector<Pose> path;     // camera poses used
  std::size_t rays = 0, returns = 0, fused_voxels = 0;
};

// All frames of `path`, fused: the measurements of each surface voxel averaged with weights 1 / sigma(z)^2
// (like a TSDF reconstruction; labels and colour of the first return),
// Poisson-disk subsampled at `spacing`, normals estimated from the fused points and turned towards the
// camera that first saw each point.
ScanResult scanMesh(const TriangleMesh& mesh, std::span<const Pose> path, const ScanParams& params, std::uint64_t seed);
// Step k of `scene` along its own camera path (seeded by seed and k), then varyScan when
// params.variation is enabled.
ScanResult scanScene(const SyntheticScene& scene, int k, const ScanParams& params, std::uint64_t seed);

}  // namespace rescan::synth
