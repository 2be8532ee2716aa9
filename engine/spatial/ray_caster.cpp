// RayCaster over Embree 3: one triangle geometry, rtcIntersect1 for single rays and rtcIntersect16 packets.
// Embree headers stay in engine/spatial/*.cpp.
#include "engine/spatial/ray_caster.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "engine/spatial/embree_device.h"

namespace rescan::spatial {

// Owns the Embree device and the committed scene (one triangle geometry, geometry id 0) and keeps the
// mesh arrays, the triangle ids and the face normals that hits report.
struct RayCaster::Impl {
  detail::EmbreeDevice device{"RayCaster"};
  RTCScene scene = nullptr;
  std::vector<Vec3f> vertices;
  std::vector<std::array<std::uint32_t, 3>> faces;
  std::vector<std::uint32_t> ids;     // per face
  std::vector<Vec3f> face_normals;    // unit, or zero for a degenerate face

  ~Impl() {
    if (scene) rtcReleaseScene(scene);  // before the device
  }
  void check(const char* what) { device.check(what); }

  RayHit toHit(float t, unsigned geom, unsigned prim) const {
    RayHit h;
    if (geom == RTC_INVALID_GEOMETRY_ID || prim >= faces.size()) return h;
    h.t = t;
    h.face = prim;
    h.id = ids[prim];
    h.normal = face_normals[prim];
    return h;
  }
};

namespace {

void fillRay(const Ray& r, RTCRayHit& rh) {
  rh.ray.org_x = r.origin.x();
  rh.ray.org_y = r.origin.y();
  rh.ray.org_z = r.origin.z();
  rh.ray.dir_x = r.direction.x();
  rh.ray.dir_y = r.direction.y();
  rh.ray.dir_z = r.direction.z();
  rh.ray.tnear = r.t_min;
  rh.ray.tfar = r.t_max;
  rh.ray.time = 0.f;
  rh.ray.mask = 0xFFFFFFFFu;  // Debian's Embree is built with ray masks: a zero mask misses everything
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

}  // namespace

RayCaster::RayCaster(const TriangleMesh& mesh, std::span<const std::uint32_t> triangle_ids) : impl_(std::make_unique<Impl>()) {
  mesh.validate("RayCaster mesh");
  if (!triangle_ids.empty() && triangle_ids.size() != mesh.faces.size())
    throw InvalidArgument("RayCaster: " + std::to_string(triangle_ids.size()) + " triangle ids for " +
                          std::to_string(mesh.faces.size()) + " faces");
  for (const auto& p : mesh.vertices.positions)
    if (!p.allFinite()) throw InvalidArgument("RayCaster: mesh has a non-finite vertex");

  Impl& m = *impl_;
  m.vertices = mesh.vertices.positions;
  m.faces = mesh.faces;
  m.ids.resize(m.faces.size());
  for (std::size_t f = 0; f < m.faces.size(); ++f) m.ids[f] = triangle_ids.empty() ? static_cast<std::uint32_t>(f) : triangle_ids[f];
  m.face_normals.resize(m.faces.size());
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto& tri = m.faces[f];
    const Vec3f n = (m.vertices[tri[1]] - m.vertices[tri[0]]).cross(m.vertices[tri[2]] - m.vertices[tri[0]]);
    const float len = n.norm();
    m.face_normals[f] = len > 0.f ? Vec3f(n / len) : Vec3f::Zero();
  }

  const auto fill = [&](RTCGeometry geom) {
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                            3 * sizeof(float), m.vertices.size()));
    auto* ib = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                    3 * sizeof(std::uint32_t), m.faces.size()));
    if (!vb || !ib) {
      m.check("rtcSetNewGeometryBuffer");
      throw Error("RayCaster: rtcSetNewGeometryBuffer returned null");
    }
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      for (int c = 0; c < 3; ++c) vb[3 * i + c] = m.vertices[i][c];
    for (std::size_t f = 0; f < m.faces.size(); ++f)
      for (int c = 0; c < 3; ++c) ib[3 * f + c] = m.faces[f][c];
  };
  detail::commitSingleGeometryScene(m.device, m.scene, RTC_BUILD_QUALITY_HIGH, RTC_GEOMETRY_TYPE_TRIANGLE, !m.faces.empty(),
                                    fill);
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

std::size_t RayCaster::faceCount() const { return impl_->faces.size(); }

RayHit RayCaster::cast(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  fillRay(ray, rh);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  return impl_->toHit(rh.ray.tfar, rh.hit.geomID, rh.hit.primID);
}

void RayCaster::cast(std::span<const Ray> rays, std::span<RayHit> hits, bool parallel) const {
  if (rays.size() != hits.size())
    throw InvalidArgument("RayCaster::cast: " + std::to_string(rays.size()) + " rays but " + std::to_string(hits.size()) + " hits");
  const Impl& m = *impl_;
  // Packets of 16 neighbouring rays (camera rays are coherent); each ray's answer is independent of the
  // packet it travels in, so the split does not change results.
  auto run = [&](std::size_t begin, std::size_t end) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 packet;
    alignas(64) int valid[16];
    for (std::size_t base = begin; base < end; base += 16) {
      const std::size_t n = std::min<std::size_t>(16, end - base);
      for (std::size_t j = 0; j < 16; ++j) {
        valid[j] = j < n ? -1 : 0;
        const Ray& r = rays[base + std::min(j, n - 1)];
        packet.ray.org_x[j] = r.origin.x();
        packet.ray.org_y[j] = r.origin.y();
        packet.ray.org_z[j] = r.origin.z();
        packet.ray.dir_x[j] = r.direction.x();
        packet.ray.dir_y[j] = r.direction.y();
        packet.ray.dir_z[j] = r.direction.z();
        packet.ray.tnear[j] = r.t_min;
        packet.ray.tfar[j] = r.t_max;
        packet.ray.time[j] = 0.f;
        packet.ray.mask[j] = 0xFFFFFFFFu;
        packet.ray.id[j] = static_cast<unsigned>(j);
        packet.ray.flags[j] = 0;
        packet.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.primID[j] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.instID[0][j] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, m.scene, &ctx, &packet);
      for (std::size_t j = 0; j < n; ++j) hits[base + j] = m.toHit(packet.ray.tfar[j], packet.hit.geomID[j], packet.hit.primID[j]);
    }
  };
  constexpr std::size_t kGrain = 1024;  // multiple of 16
  if (!parallel || rays.size() <= kGrain) {
    run(0, rays.size());
    return;
  }
  const std::size_t chunks = (rays.size() + kGrain - 1) / kGrain;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) run(c * kGrain, std::min(rays.size(), (c + 1) * kGrain));
  });
}

std::vector<RayHit> RayCaster::cast(std::span<const Ray> rays, bool parallel) const {
  std::vector<RayHit> hits(rays.size());
  cast(rays, hits, parallel);
  return hits;
}

}  // namespace rescan::spatial
