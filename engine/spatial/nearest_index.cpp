// NearestIndex over Embree 3: one user geometry whose primitives are the points (degenerate boxes), and
// rtcPointQuery with a callback that keeps the nearest compatible point and shrinks the query radius.
// Embree headers stay in engine/spatial/*.cpp.
#include "engine/spatial/nearest_index.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "engine/spatial/embree_device.h"

namespace rescan::spatial {

struct NearestIndex::Impl {
  detail::EmbreeDevice device{"NearestIndex"};
  RTCScene scene = nullptr;
  std::vector<Vec3f> points;
  std::vector<Vec3f> normals;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);  // before the device
  }
};

namespace {

void pointBounds(const RTCBoundsFunctionArguments* args) {
  const auto* pts = static_cast<const Vec3f*>(args->geometryUserPtr);
  const Vec3f& p = pts[args->primID];
  RTCBounds* b = args->bounds_o;
  b->lower_x = b->upper_x = p.x();
  b->lower_y = b->upper_y = p.y();
  b->lower_z = b->upper_z = p.z();
  b->align0 = b->align1 = 0.f;
}

struct QueryState {
  const Vec3f* points = nullptr;
  const Vec3f* normals = nullptr;  // null: no normal test
  Vec3f q = Vec3f::Zero();
  Vec3f qn = Vec3f::Zero();
  float min_cos = -2.f;
  float max_d2 = 0.f;
  float best_d2 = std::numeric_limits<float>::infinity();
  std::int64_t best = -1;
};

bool queryCallback(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<QueryState*>(args->userPtr);
  const unsigned i = args->primID;
  const Vec3f d = s->points[i] - s->q;
  const float d2 = d.squaredNorm();
  if (d2 > s->max_d2) return false;
  if (d2 > s->best_d2 || (d2 == s->best_d2 && static_cast<std::int64_t>(i) > s->best)) return false;
  if (s->normals && s->normals[i].dot(s->qn) < s->min_cos) return false;
  s->best_d2 = d2;
  s->best = static_cast<std::int64_t>(i);
  // Shrink the search sphere, a little above the best distance so that points at exactly the same
  // distance are still visited and the lowest index wins whatever the traversal order.
  const float r = std::sqrt(d2) * (1.f + 1e-5f) + 1e-7f;
  if (r < args->query->radius) {
    args->query->radius = r;
    return true;
  }
  return false;
}

}  // namespace

NearestIndex::NearestIndex(std::span<const Vec3f> points, std::span<const Vec3f> normals) : impl_(std::make_unique<Impl>()) {
  if (!normals.empty() && normals.size() != points.size())
    throw InvalidArgument("NearestIndex: " + std::to_string(normals.size()) + " normals for " + std::to_string(points.size()) + " points");
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw InvalidArgument("NearestIndex: too many points (" + std::to_string(points.size()) + ")");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite()) throw InvalidArgument("NearestIndex: point " + std::to_string(i) + " is not finite");
  for (std::size_t i = 0; i < normals.size(); ++i)
    if (!normals[i].allFinite()) throw InvalidArgument("NearestIndex: normal " + std::to_string(i) + " is not finite");

  Impl& m = *impl_;
  m.points.assign(points.begin(), points.end());
  m.normals.assign(normals.begin(), normals.end());
  const auto fill = [&](RTCGeometry geom) {
    rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(m.points.size()));
    rtcSetGeometryUserData(geom, m.points.data());
    rtcSetGeometryBoundsFunction(geom, &pointBounds, m.points.data());
  };
  detail::commitSingleGeometryScene(m.device, m.scene, RTC_BUILD_QUALITY_MEDIUM, RTC_GEOMETRY_TYPE_USER, !m.points.empty(),
                                    fill);
}

NearestIndex::~NearestIndex() = default;
NearestIndex::NearestIndex(NearestIndex&&) noexcept = default;
NearestIndex& NearestIndex::operator=(NearestIndex&&) noexcept = default;

std::size_t NearestIndex::size() const { return impl_->points.size(); }
bool NearestIndex::hasNormals() const { return !impl_->normals.empty(); }

std::vector<NearestHit> NearestIndex::nearest(std::span<const Vec3f> queries, float max_dist) const {
  return nearest(queries, {}, max_dist, -2.f);
}

std::vector<NearestHit> NearestIndex::nearest(std::span<const Vec3f> queries, std::span<const Vec3f> query_normals,
                                              float max_dist, float min_cos) const {
  if (!(max_dist >= 0.f) || !std::isfinite(max_dist))
    throw InvalidArgument("NearestIndex::nearest: max_dist must be finite and >= 0, got " + std::to_string(max_dist));
  const bool use_normals = min_cos > -1.5f;
  if (use_normals && query_normals.size() != queries.size())
    throw InvalidArgument("NearestIndex::nearest: " + std::to_string(query_normals.size()) + " query normals for " +
                          std::to_string(queries.size()) + " queries");
  if (std::isnan(min_cos)) throw InvalidArgument("NearestIndex::nearest: min_cos is NaN");
  std::vector<NearestHit> hits(queries.size());
  const Impl& m = *impl_;
  if (m.points.empty() || queries.empty()) return hits;
  const float max_d2 = max_dist * max_dist;
  auto run = [&](std::size_t begin, std::size_t end) {
    RTCPointQueryContext ctx;
    for (std::size_t i = begin; i < end; ++i) {
      const Vec3f& q = queries[i];
      if (!q.allFinite()) continue;
      QueryState s;
      s.points = m.points.data();
      s.q = q;
      s.max_d2 = max_d2;
      if (use_normals && !m.normals.empty()) {
        const Vec3f qn = query_normals[i];
        const float len = qn.norm();
        if (std::isfinite(len) && len > 0.f) {
          s.normals = m.normals.data();
          s.qn = qn / len;
          s.min_cos = min_cos;
        }
      }
      RTCPointQuery pq;
      pq.x = q.x();
      pq.y = q.y();
      pq.z = q.z();
      pq.time = 0.f;
      pq.radius = max_dist * (1.f + 1e-5f) + 1e-7f;
      rtcInitPointQueryContext(&ctx);
      rtcPointQuery(m.scene, &pq, &ctx, &queryCallback, &s);
      if (s.best >= 0) hits[i] = NearestHit{s.best, std::sqrt(s.best_d2)};
    }
  };
  constexpr std::size_t kGrain = 512;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) { run(r.begin(), r.end()); });
  return hits;
}

}  // namespace rescan::spatial
