#pragma once
// NearestIndex: nearest-point queries over a fixed point set (Embree 3 rtcPointQuery over a user
// geometry of points, behind a pimpl; no Embree type is visible here). Built once (the constructor runs
// the commit, so an index that exists is always queryable), then queried read-only from any thread.
//
// Contract:
//  - The points (and normals, when given) are copied.
//  - A query answers the indexed point nearest to it within max_dist (inclusive, metres), or index -1.
//    With normals on both sides and a cosine limit, only points whose normal is within the angle of the
//    query normal count (the nearest *compatible* point, not the nearest point then a test).
//  - Ties in distance go to the lowest index, so answers depend only on the inputs, never on the thread
//    count or the BVH traversal order.
//  - max_dist must be finite: Embree's point query (rtcPointQuery) is fast near the points and slow far
//    from them, so every query's radius is bounded.
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "engine/core/math.h"

namespace rescan::spatial {

struct NearestHit {
  std::int64_t index = -1;                               // into the indexed points, -1 when none
  float distance = std::numeric_limits<float>::infinity();  // metres (infinity when none)
  bool hit() const { return index >= 0; }
};

class NearestIndex {
 public:
  // `normals`: empty or one unit normal per point. Throws InvalidArgument for a non-finite point or
  // normal, a normals size that is neither 0 nor points.size(), or more than 2^31-1 points. An empty
  // point set is allowed (every query misses).
  explicit NearestIndex(std::span<const Vec3f> points, std::span<const Vec3f> normals = {});
  ~NearestIndex();
  NearestIndex(NearestIndex&&) noexcept;
  NearestIndex& operator=(NearestIndex&&) noexcept;
  NearestIndex(const NearestIndex&) = delete;
  NearestIndex& operator=(const NearestIndex&) = delete;

  std::size_t size() const;
  bool hasNormals() const;

  // One hit per query, in query order. Runs in parallel (TBB). Throws InvalidArgument for a negative,
  // NaN or infinite max_dist. A non-finite query misses (index -1).
  std::vector<NearestHit> nearest(std::span<const Vec3f> queries, float max_dist) const;

  // As above, counting only points whose normal n satisfies dot(n, query normal) >= min_cos
  // (min_cos = cos(70 degrees) for the transfer). query_normals must have one entry per query
  // (InvalidArgument otherwise). Without indexed normals, or for a zero / non-finite query normal,
  // the normal test is skipped for that query.
  std::vector<NearestHit> nearest(std::span<const Vec3f> queries, std::span<const Vec3f> query_normals,
                                  float max_dist, float min_cos) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rescan::spatial
