#pragma once
// Cameras for pictures of a room (docs/render.md, "Views"), fitted automatically to its bounds (+Y up,
// metres). CPU only. Projection follows Vulkan conventions: clip = proj * view * world, NDC y points down
// (row 0 of the image is the top), depth 0 (near) .. 1 (far). View space is right-handed, the camera looks
// along -Z.
#include <span>
#include <string_view>
#include <vector>

#include "engine/core/math.h"
#include "engine/core/point_cloud.h"

namespace rescan::render {

using Mat4f = Eigen::Matrix4f;
using Vec4f = Eigen::Vector4f;

enum class View { kTopDown, kThreeQuarter };
// "top" / "top-down", "three-quarter" / "3/4"; throws InvalidArgument otherwise.
View parseView(std::string_view text);
std::string_view viewName(View view);

struct Camera {
  Mat4f view = Mat4f::Identity();  // world -> view
  Mat4f proj = Mat4f::Identity();  // view -> clip
  Vec3f eye = Vec3f::Zero();       // world position (for an orthographic camera: a point behind the scene)
  Vec3f forward{0.f, 0.f, -1.f};   // world unit viewing direction
  bool orthographic = false;
  int width = 1280;                // pixels the projection's aspect ratio was fitted to
  int height = 960;
  // Cut-away half-spaces: a point p is kept when n.dot(p) + d >= 0 for every plane (n, d) = (x, y, z, w).
  std::vector<Vec4f> keep_planes;

  Mat4f viewProj() const { return proj * view; }
  // Pixel coordinates (x right, y down, pixel centres at +0.5) and depth in [0, 1] of a world point;
  // z outside [0, 1] when it is outside the depth range.
  Vec3f project(const Vec3f& world) const;
  bool keeps(const Vec3f& p) const;
  // Pixels per metre at clip w = 1 (perspective: divide by the view depth in metres).
  float pixelsPerMetre() const { return std::abs(proj(1, 1)) * 0.5f * static_cast<float>(height); }
};

struct CameraParams {
  float margin = 0.07f;           // fraction of the image left free on each side (room for the title)
  float fov_y = 0.7f;             // radians (about 40 degrees), three-quarter view
  float azimuth = 0.7854f;        // radians about +Y from +Z towards +X: the three-quarter eye's side (45 deg)
  float elevation = 0.6109f;      // radians above the horizon (35 degrees)
  bool cut_ceiling = true;        // drop points above the bounds' top minus ceiling_band
  float ceiling_band = 0.25f;     // metres
  bool cut_near_walls = true;     // three-quarter view: drop the wall slabs on the camera's side
  float wall_band = 0.15f;        // metres from the bounds' faces
};

// Looking straight down (-Y) at the centre of `bounds`, +X to the right and -Z up the image, orthographic,
// the whole x-z extent visible. Throws InvalidArgument for empty or non-finite bounds or a bad size.
Camera topDownCamera(const Aabb& bounds, int width, int height, const CameraParams& params = {});
// Perspective from above one corner (azimuth, elevation), at the distance where every corner of `bounds`
// is in view; cuts away the ceiling and the two walls nearest the eye.
Camera threeQuarterCamera(const Aabb& bounds, int width, int height, const CameraParams& params = {});
Camera fitCamera(View view, const Aabb& bounds, int width, int height, const CameraParams& params = {});

// Bounds of the central share of the points per axis (the `trim` fraction cut at each end, e.g. 0.001),
// robust to a few stray points. Deterministic. Empty for an empty span.
Aabb robustBounds(std::span<const Vec3f> points, float trim = 0.001f);

// Indices of the points `camera` keeps (its cut-away planes), ascending.
std::vector<std::uint32_t> keptPoints(const Camera& camera, std::span<const Vec3f> points);

}  // namespace rescan::render
