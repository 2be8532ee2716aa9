#pragma once
// RayCaster: batch ray casting against a static triangle mesh (Embree 3 behind a pimpl; no Embree type
// is visible here). Built once, then queried read-only from any number of threads.
//
// Contract:
//  - The mesh is copied; later changes to it do not affect the caster.
//  - Every face may carry a caller id (`triangle_ids`, one per face; default: the face index). A hit
//    reports both the face index and that id.
//  - Hits are exact up to Embree's watertight triangle test; the reported normal is the unit geometric
//    normal of the hit face, cross(v1 - v0, v2 - v0) normalised (outward for counter-clockwise faces),
//    not flipped towards the ray.
//  - Results depend only on the rays, never on the thread count.
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "engine/core/mesh.h"

namespace rescan::spatial {

inline constexpr std::uint32_t kNoHit = std::numeric_limits<std::uint32_t>::max();

struct Ray {
  Vec3f origin = Vec3f::Zero();
  Vec3f direction = Vec3f::UnitZ();  // need not be unit length; distances are in units of |direction|
  float t_min = 0.f;                 // hits closer than this are ignored
  float t_max = std::numeric_limits<float>::infinity();
};

struct RayHit {
  float t = std::numeric_limits<float>::infinity();  // ray parameter of the hit (metres for a unit direction)
  std::uint32_t face = kNoHit;                       // face index into the mesh, kNoHit when missed
  std::uint32_t id = kNoHit;                         // triangle_ids[face] (or the face index)
  Vec3f normal = Vec3f::Zero();                      // unit geometric normal of the face
  bool hit() const { return face != kNoHit; }
};

class RayCaster {
 public:
  // Throws InvalidArgument for an inconsistent mesh (bad face index), non-finite vertices, or
  // triangle_ids whose size is neither 0 nor mesh.faces.size(). An empty mesh is allowed (every ray misses).
  explicit RayCaster(const TriangleMesh& mesh, std::span<const std::uint32_t> triangle_ids = {});
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  std::size_t faceCount() const;

  // The first hit along one ray.
  RayHit cast(const Ray& ray) const;
  // The first hit along every ray; hits.size() must equal rays.size() (InvalidArgument otherwise).
  // Runs in parallel (TBB) when `parallel`; the answer is the same either way.
  void cast(std::span<const Ray> rays, std::span<RayHit> hits, bool parallel = true) const;
  std::vector<RayHit> cast(std::span<const Ray> rays, bool parallel = true) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescan::spatial
