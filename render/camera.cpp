// Camera fitting: top-down orthographic and three-quarter perspective views of a room, with the ceiling and
// the near walls cut away so the furniture is visible (docs/render.md, "Views").
#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/error.h"

namespace rescan::render {
namespace {

void checkArgs(const char* fn, const Aabb& b, int width, int height) {
  if (b.empty() || !b.min.allFinite() || !b.max.allFinite())
    throw InvalidArgument(std::string(fn) + ": bounds are empty or not finite");
  if (width <= 0 || height <= 0 || width > 32768 || height > 32768)
    throw InvalidArgument(std::string(fn) + ": bad image size " + std::to_string(width) + "x" + std::to_string(height));
}

Mat4f lookAt(const Vec3f& eye, const Vec3f& forward, const Vec3f& up_hint) {
  const Vec3f f = forward.normalized();
  const Vec3f r = f.cross(up_hint).normalized();
  const Vec3f u = r.cross(f);
  Mat4f m = Mat4f::Identity();
  m.block<1, 3>(0, 0) = r.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -r.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

std::array<Vec3f, 8> corners(const Aabb& b) {
  std::array<Vec3f, 8> c;
  for (int i = 0; i < 8; ++i)
    c[static_cast<std::size_t>(i)] = Vec3f(i & 1 ? b.max.x() : b.min.x(), i & 2 ? b.max.y() : b.min.y(), i & 4 ? b.max.z() : b.min.z());
  return c;
}

}  // namespace

View parseView(std::string_view text) {
  if (text == "top" || text == "top-down" || text == "topdown") return View::kTopDown;
  if (text == "three-quarter" || text == "3/4" || text == "perspective") return View::kThreeQuarter;
  throw InvalidArgument("parseView: unknown view '" + std::string(text) + "' (expected top or three-quarter)");
}

std::string_view viewName(View view) { return view == View::kTopDown ? "top" : "three-quarter"; }

Vec3f Camera::project(const Vec3f& world) const {
  const Vec4f c = viewProj() * Vec4f(world.x(), world.y(), world.z(), 1.f);
  const float w = c.w();
  return {(c.x() / w * 0.5f + 0.5f) * static_cast<float>(width), (c.y() / w * 0.5f + 0.5f) * static_cast<float>(height),
          c.z() / w};
}

bool Camera::keeps(const Vec3f& p) const {
  for (const Vec4f& pl : keep_planes)
    if (pl.head<3>().dot(p) + pl.w() < 0.f) return false;
  return true;
}

Camera topDownCamera(const Aabb& bounds, int width, int height, const CameraParams& params) {
  checkArgs("topDownCamera", bounds, width, height);
  Camera cam;
  cam.width = width;
  cam.height = height;
  cam.orthographic = true;
  const Vec3f c = bounds.center(), s = bounds.size();
  cam.forward = Vec3f(0.f, -1.f, 0.f);
  cam.eye = Vec3f(c.x(), bounds.max.y() + 1.f, c.z());
  cam.view = lookAt(cam.eye, cam.forward, Vec3f(0.f, 0.f, -1.f));
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  const float fill = 1.f - 2.f * std::clamp(params.margin, 0.f, 0.45f);
  float hh = std::max(0.5f * s.z(), 0.5f * s.x() / aspect) / fill;
  hh = std::max(hh, 1e-3f);
  const float hw = hh * aspect;
  const float near = 0.01f, far = s.y() + 2.f;
  cam.proj = Mat4f::Zero();
  cam.proj(0, 0) = 1.f / hw;
  cam.proj(1, 1) = -1.f / hh;
  cam.proj(2, 2) = -1.f / (far - near);
  cam.proj(2, 3) = -near / (far - near);
  cam.proj(3, 3) = 1.f;
  if (params.cut_ceiling && s.y() > 2.f * params.ceiling_band)
    cam.keep_planes.push_back(Vec4f(0.f, -1.f, 0.f, bounds.max.y() - params.ceiling_band));
  return cam;
}

Camera threeQuarterCamera(const Aabb& bounds, int width, int height, const CameraParams& params) {
  checkArgs("threeQuarterCamera", bounds, width, height);
  if (!(params.fov_y > 0.05f && params.fov_y < 3.0f))
    throw InvalidArgument("threeQuarterCamera: fov_y " + std::to_string(params.fov_y) + " outside (0.05, 3) radians");
  Camera cam;
  cam.width = width;
  cam.height = height;
  const Vec3f c = bounds.center();
  const float ce = std::cos(params.elevation), se = std::sin(params.elevation);
  const Vec3f to_eye(ce * std::sin(params.azimuth), se, ce * std::cos(params.azimuth));
  cam.forward = -to_eye;
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  const float fill = 1.f - 2.f * std::clamp(params.margin, 0.f, 0.45f);
  const float ty = std::tan(0.5f * params.fov_y) * fill, tx = ty * aspect;
  // What stays visible: the bounds less the cut-away ceiling band.
  Aabb shown = bounds;
  if (params.cut_ceiling && bounds.size().y() > 2.f * params.ceiling_band) shown.max.y() = bounds.max.y() - params.ceiling_band;
  // View basis at the centre; the distance where every corner fits: |x| / (dist - z) <= tx and likewise y.
  const Mat4f basis = lookAt(Vec3f::Zero(), cam.forward, Vec3f::UnitY());
  float dist = 0.f, radius = 0.f;
  for (const Vec3f& p : corners(shown)) {
    const Vec3f v = basis.block<3, 3>(0, 0) * (p - c);
    // v.z() > 0 is towards the eye.
    dist = std::max(dist, v.z() + std::abs(v.x()) / tx);
    dist = std::max(dist, v.z() + std::abs(v.y()) / ty);
    radius = std::max(radius, (p - c).norm());
  }
  dist = std::max(dist, 1e-2f);
  cam.eye = c + to_eye * dist;
  cam.view = lookAt(cam.eye, cam.forward, Vec3f::UnitY());
  // Exact extent of the corners in tangent space (u = x / depth, v = y / depth), then an off-axis
  // projection (lens shift) that centres and fills it: the room is not drawn off-centre or small.
  float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f;
  for (const Vec3f& p : corners(shown)) {
    const Vec4f v = cam.view * Vec4f(p.x(), p.y(), p.z(), 1.f);
    const float depth = std::max(-v.z(), 1e-3f);
    umin = std::min(umin, v.x() / depth);
    umax = std::max(umax, v.x() / depth);
    vmin = std::min(vmin, v.y() / depth);
    vmax = std::max(vmax, v.y() / depth);
  }
  const float uc = 0.5f * (umin + umax), vc = 0.5f * (vmin + vmax);
  const float hu = std::max(0.5f * (umax - umin), 1e-6f), hv = std::max(0.5f * (vmax - vmin), 1e-6f);
  const float sy = fill / std::max(hv, hu / aspect), sx = sy / aspect;
  const float near = std::max(0.01f, dist - radius - 0.1f), far = dist + radius + 0.1f;
  cam.proj = Mat4f::Zero();
  cam.proj(0, 0) = sx;
  cam.proj(0, 2) = sx * uc;
  cam.proj(1, 1) = -sy;
  cam.proj(1, 2) = -sy * vc;
  cam.proj(2, 2) = far / (near - far);
  cam.proj(2, 3) = near * far / (near - far);
  cam.proj(3, 2) = -1.f;
  const Vec3f s = bounds.size();
  if (params.cut_ceiling && s.y() > 2.f * params.ceiling_band)
    cam.keep_planes.push_back(Vec4f(0.f, -1.f, 0.f, bounds.max.y() - params.ceiling_band));
  if (params.cut_near_walls) {
    // The walls on the eye's side: x near max when the eye is at +x, near min otherwise (same for z).
    if (std::abs(to_eye.x()) > 1e-3f && s.x() > 4.f * params.wall_band) {
      if (to_eye.x() > 0) cam.keep_planes.push_back(Vec4f(-1.f, 0.f, 0.f, bounds.max.x() - params.wall_band));
      else cam.keep_planes.push_back(Vec4f(1.f, 0.f, 0.f, -(bounds.min.x() + params.wall_band)));
    }
    if (std::abs(to_eye.z()) > 1e-3f && s.z() > 4.f * params.wall_band) {
      if (to_eye.z() > 0) cam.keep_planes.push_back(Vec4f(0.f, 0.f, -1.f, bounds.max.z() - params.wall_band));
      else cam.keep_planes.push_back(Vec4f(0.f, 0.f, 1.f, -(bounds.min.z() + params.wall_band)));
    }
  }
  return cam;
}

Camera fitCamera(View view, const Aabb& bounds, int width, int height, const CameraParams& params) {
  return view == View::kTopDown ? topDownCamera(bounds, width, height, params)
                                : threeQuarterCamera(bounds, width, height, params);
}

Aabb robustBounds(std::span<const Vec3f> points, float trim) {
  Aabb b;
  if (points.empty()) return b;
  if (!(trim >= 0.f && trim < 0.5f)) throw InvalidArgument("robustBounds: trim " + std::to_string(trim) + " outside [0, 0.5)");
  std::vector<float> v;
  v.reserve(points.size());
  for (int a = 0; a < 3; ++a) {
    v.clear();
    for (const Vec3f& p : points)
      if (std::isfinite(p[a])) v.push_back(p[a]);
    if (v.empty()) return Aabb{};
    const std::size_t m = v.size();
    const std::size_t l = std::min(static_cast<std::size_t>(std::floor(trim * static_cast<float>(m))), m - 1);
    const std::size_t h = std::max(l, m - 1 - l);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(l), v.end());
    b.min[a] = v[l];
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
    b.max[a] = v[h];
  }
  return b;
}

std::vector<std::uint32_t> keptPoints(const Camera& camera, std::span<const Vec3f> points) {
  std::vector<std::uint32_t> out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    if (camera.keeps(points[i])) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

}  // namespace rescan::render
