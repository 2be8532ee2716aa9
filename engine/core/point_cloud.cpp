#include "engine/core/point_cloud.h"

#include <cmath>

#include "engine/core/error.h"
#include "engine/core/mesh.h"

namespace rescan {
namespace {
template <typename V>
void checkSize(const V& v, std::size_t n, const std::string& what, const char* field) {
  if (!v.empty() && v.size() != n) {
    throw InvalidArgument(what + ": attribute '" + field + "' has " + std::to_string(v.size()) + " entries for " +
                          std::to_string(n) + " points");
  }
}
}  // namespace

void PointCloud::validate(const std::string& what) const {
  const std::size_t n = positions.size();
  checkSize(normals, n, what, "normals");
  checkSize(colors, n, what, "colors");
  checkSize(radius, n, what, "radius");
  checkSize(class_id, n, what, "class_id");
  checkSize(instance_id, n, what, "instance_id");
}

void PointCloud::reserve(std::size_t n) {
  positions.reserve(n);
  normals.reserve(n);
  colors.reserve(n);
  radius.reserve(n);
  class_id.reserve(n);
  instance_id.reserve(n);
}

void PointCloud::appendFrom(const PointCloud& o, std::size_t i) {
  const bool first = positions.empty();
  auto take = [&](auto& dst, const auto& src, bool has) {
    if (first ? !src.empty() : has) {
      if (src.empty()) throw InvalidArgument("PointCloud::appendFrom: source lacks an attribute this cloud has");
      dst.push_back(src[i]);
    }
  };
  const bool hn = hasNormals(), hc = hasColors(), hr = hasRadius(), hk = hasClasses(), hi = hasInstances();
  positions.push_back(o.positions.at(i));
  take(normals, o.normals, hn);
  take(colors, o.colors, hc);
  take(radius, o.radius, hr);
  take(class_id, o.class_id, hk);
  take(instance_id, o.instance_id, hi);
}

void PointCloud::clearAttributes() {
  normals.clear();
  colors.clear();
  radius.clear();
  class_id.clear();
  instance_id.clear();
}

Aabb bounds(const PointCloud& cloud) { return boundsOf(cloud.positions); }

PointCloud subset(const PointCloud& c, std::span<const std::uint32_t> idx) {
  c.validate("subset");
  PointCloud out;
  const std::size_t n = c.size();
  for (auto i : idx)
    if (i >= n) throw InvalidArgument("subset: index " + std::to_string(i) + " out of range for " + std::to_string(n) + " points");
  auto pick = [&](auto& dst, const auto& src) {
    if (src.empty()) return;
    dst.resize(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) dst[k] = src[idx[k]];
  };
  pick(out.positions, c.positions);
  pick(out.normals, c.normals);
  pick(out.colors, c.colors);
  pick(out.radius, c.radius);
  pick(out.class_id, c.class_id);
  pick(out.instance_id, c.instance_id);
  return out;
}

PointCloud transformed(const PointCloud& c, const Pose& pose) {
  PointCloud out = c;
  for (auto& p : out.positions) p = pose.apply(p);
  for (auto& n : out.normals) n = pose.rotate(n);
  return out;
}

PointCloud concatenate(const PointCloud& a, const PointCloud& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  PointCloud out;
  auto join = [](auto& dst, const auto& x, const auto& y) {
    if (x.empty() || y.empty()) return;
    dst.reserve(x.size() + y.size());
    dst.insert(dst.end(), x.begin(), x.end());
    dst.insert(dst.end(), y.begin(), y.end());
  };
  join(out.positions, a.positions, b.positions);
  join(out.normals, a.normals, b.normals);
  join(out.colors, a.colors, b.colors);
  join(out.radius, a.radius, b.radius);
  join(out.class_id, a.class_id, b.class_id);
  join(out.instance_id, a.instance_id, b.instance_id);
  return out;
}

std::int64_t firstNonFinite(const PointCloud& c) {
  for (std::size_t i = 0; i < c.positions.size(); ++i)
    if (!c.positions[i].allFinite()) return static_cast<std::int64_t>(i);
  return -1;
}

void TriangleMesh::validate(const std::string& what) const {
  vertices.validate(what);
  const std::size_t n = vertices.size();
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (auto v : faces[f])
      if (v >= n)
        throw InvalidArgument(what + ": face " + std::to_string(f) + " references vertex " + std::to_string(v) +
                              " of " + std::to_string(n));
}

double TriangleMesh::area() const {
  double a = 0;
  for (const auto& f : faces) {
    const Vec3d p0 = vertices.positions[f[0]].cast<double>();
    const Vec3d p1 = vertices.positions[f[1]].cast<double>();
    const Vec3d p2 = vertices.positions[f[2]].cast<double>();
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

TriangleMesh transformed(const TriangleMesh& m, const Pose& pose) { return {transformed(m.vertices, pose), m.faces}; }

}  // namespace rescan
