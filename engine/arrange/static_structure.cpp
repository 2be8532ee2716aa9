#include "engine/arrange/static_structure.h"

#include <Eigen/Eigenvalues>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "engine/points/grid_index.h"

namespace rescan::arrange {
namespace {

constexpr double kPi = 3.14159265358979323846;
double rad(double deg) { return deg * kPi / 180.0; }

void checkParams(const StaticParams& p) {
  const auto bad = [](const char* name, double v) {
    std::ostringstream os;
    os << "detectStaticStructure: " << name << " out of range: " << v;
    throw InvalidArgument(os.str());
  };
  if (!(p.inlier_distance > 0.f) || !std::isfinite(p.inlier_distance)) bad("inlier_distance", p.inlier_distance);
  if (!(p.floor_max_angle_deg > 0.f && p.floor_max_angle_deg < 90.f)) bad("floor_max_angle_deg", p.floor_max_angle_deg);
  if (!(p.normal_agreement_deg > 0.f && p.normal_agreement_deg < 90.f)) bad("normal_agreement_deg", p.normal_agreement_deg);
  if (p.iterations < 1 || p.iterations > 1000000) bad("iterations", p.iterations);
  if (p.sample_points < 3) bad("sample_points", p.sample_points);
  if (p.max_walls < 0 || p.max_walls > 1000) bad("max_walls", p.max_walls);
  if (!(p.component_cell > 0.f) || !std::isfinite(p.component_cell)) bad("component_cell", p.component_cell);
  if (!(p.min_component_area > 0.f) || !std::isfinite(p.min_component_area)) bad("min_component_area", p.min_component_area);
  if (!(p.min_wall_height >= 0.f) || !std::isfinite(p.min_wall_height)) bad("min_wall_height", p.min_wall_height);
  if (!std::isfinite(p.ceiling_min_height)) bad("ceiling_min_height", p.ceiling_min_height);
}

enum class Kind { kHorizontal, kWall };

struct Context {
  const PointCloud& scan;
  const StaticParams& params;
  bool normals = false;
  double cos_agree = 0.0;
};

// Plane through the inliers by least squares: PCA in 3D (horizontal planes, normal kept within the floor
// angle of +-Y by the caller) or a line fit in x-z (walls, whose normal stays horizontal).
bool fitPlane(const Context& ctx, const std::vector<std::uint32_t>& idx, Kind kind, Plane& plane) {
  if (idx.size() < 3) return false;
  Vec3d mean = Vec3d::Zero();
  for (const auto i : idx) mean += ctx.scan.positions[i].cast<double>();
  mean /= static_cast<double>(idx.size());
  Mat3d cov = Mat3d::Zero();
  for (const auto i : idx) {
    const Vec3d d = ctx.scan.positions[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  Vec3d n;
  if (kind == Kind::kWall) {
    Eigen::Matrix2d c2;
    c2 << cov(0, 0), cov(0, 2), cov(2, 0), cov(2, 2);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(c2);
    const Eigen::Vector2d v = es.eigenvectors().col(0);
    n = Vec3d(v.x(), 0.0, v.y());
  } else {
    Eigen::SelfAdjointEigenSolver<Mat3d> es(cov);
    n = es.eigenvectors().col(0);
  }
  if (!n.allFinite() || n.norm() < 1e-9) return false;
  n.normalize();
  const Vec3d old = plane.normal;
  if (n.dot(old) < 0.0) n = -n;
  plane.normal = n;
  plane.offset = -n.dot(mean);
  return true;
}

bool isInlier(const Context& ctx, const Plane& pl, std::uint32_t i) {
  if (std::abs(pl.distance(ctx.scan.positions[i])) > ctx.params.inlier_distance) return false;
  if (ctx.normals) {
    const double c = std::abs(pl.normal.dot(ctx.scan.normals[i].cast<double>()));
    if (c < ctx.cos_agree) return false;
  }
  return true;
}

// RANSAC over `cand` (point indices). Hypotheses: three points (horizontal: normal within max_angle of
// +Y, oriented towards +Y) or two points and +Y (walls). Scored on a fixed subsample. Returns false when no
// valid hypothesis was found.
bool ransac(const Context& ctx, const std::vector<std::uint32_t>& cand, Kind kind, double cos_max_angle, Rng& rng,
            Plane& best) {
  if (cand.size() < 3) return false;
  const StaticParams& p = ctx.params;
  std::vector<std::uint32_t> sample;
  const std::size_t ns = std::min<std::size_t>(cand.size(), static_cast<std::size_t>(p.sample_points));
  sample.reserve(ns);
  const double stride = static_cast<double>(cand.size()) / static_cast<double>(ns);
  for (std::size_t k = 0; k < ns; ++k) sample.push_back(cand[static_cast<std::size_t>(static_cast<double>(k) * stride)]);
  // The hypotheses are drawn in order (the same draws as one loop would make), then counted in parallel;
  // the first with the most inliers wins, as in a serial loop.
  const auto& P = ctx.scan.positions;
  std::vector<Plane> hyp;
  hyp.reserve(static_cast<std::size_t>(std::max(p.iterations, 0)));
  for (int it = 0; it < p.iterations; ++it) {
    const Vec3d a = P[cand[rng.index(cand.size())]].cast<double>();
    const Vec3d b = P[cand[rng.index(cand.size())]].cast<double>();
    Plane h;
    if (kind == Kind::kWall) {
      const Vec3d d = b - a;
      Vec3d n(-d.z(), 0.0, d.x());
      if (n.norm() < 0.05) continue;  // points closer than 5 cm on the floor plane: direction unreliable
      h.normal = n.normalized();
    } else {
      const Vec3d c = P[cand[rng.index(cand.size())]].cast<double>();
      Vec3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-6) continue;
      n.normalize();
      if (n.y() < 0.0) n = -n;
      if (n.y() < cos_max_angle) continue;
      h.normal = n;
    }
    h.offset = -h.normal.dot(a);
    hyp.push_back(h);
  }
  // The sample is copied once into contiguous double arrays (one per coordinate), so that counting
  // streams through memory and vectorises instead of gathering and converting each point per hypothesis.
  // The test is isInlier's in the same arithmetic, so the counts are identical; it only lacks the early exits.
  const std::size_t m = sample.size();
  std::vector<double> soa(6 * m);
  for (std::size_t k = 0; k < m; ++k)
    for (int a = 0; a < 3; ++a) {
      soa[a * m + k] = static_cast<double>(P[sample[k]][a]);
      soa[(3 + a) * m + k] = ctx.normals ? static_cast<double>(ctx.scan.normals[sample[k]][a]) : 1.0;
    }
  const double max_d = p.inlier_distance;
  const double cos_agree = ctx.normals ? ctx.cos_agree : 0.0;  // without normals every point agrees
  std::vector<std::size_t> counts(hyp.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, hyp.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
    const double *x = soa.data(), *y = x + m, *z = y + m, *nx = z + m, *ny = nx + m, *nz = ny + m;
    for (std::size_t h = r.begin(); h != r.end(); ++h) {
      const double a = hyp[h].normal.x(), b = hyp[h].normal.y(), c = hyp[h].normal.z(), o = hyp[h].offset;
      double n = 0.0;  // a count of at most m < 2^53, exact in a double; GCC vectorises this form only
      for (std::size_t k = 0; k < m; ++k) {
        const bool near = std::abs(a * x[k] + b * y[k] + c * z[k] + o) <= max_d;
        const bool agree = std::abs(a * nx[k] + b * ny[k] + c * nz[k]) >= cos_agree;
        n += near & agree ? 1.0 : 0.0;
      }
      counts[h] = static_cast<std::size_t>(n);
    }
  });
  std::size_t best_count = 0;
  bool found = false;
  for (std::size_t h = 0; h < hyp.size(); ++h)
    if (counts[h] > best_count) {
      best_count = counts[h];
      best = hyp[h];
      found = true;
    }
  if (!found) return false;
  // Two rounds of least-squares refinement on the full candidate set.
  for (int round = 0; round < 2; ++round) {
    std::vector<std::uint32_t> in;
    for (const auto i : cand)
      if (isInlier(ctx, best, i)) in.push_back(i);
    Plane refined = best;
    if (!fitPlane(ctx, in, kind, refined)) break;
    if (kind == Kind::kHorizontal && std::abs(refined.normal.y()) < cos_max_angle) break;
    best = refined;
  }
  return true;
}

// Connected pieces (component_cell voxels, 26-neighbourhood) of `idx`; returns the points of the pieces with
// at least min_points points and a vertical extent of at least min_height.
std::vector<std::uint32_t> bigComponents(const Context& ctx, const std::vector<std::uint32_t>& idx, std::size_t min_points,
                                         double min_height) {
  if (idx.empty()) return {};
  const double inv = 1.0 / ctx.params.component_cell;
  const auto& P = ctx.scan.positions;
  auto cellOf = [&](std::uint32_t i) {
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = static_cast<std::int64_t>(std::floor(static_cast<double>(P[i][a]) * inv)) + (1 << 20);
    return (static_cast<std::uint64_t>(c[0]) << 42) | (static_cast<std::uint64_t>(c[1]) << 21) | static_cast<std::uint64_t>(c[2]);
  };
  std::vector<std::uint64_t> point_cell(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) point_cell[k] = cellOf(idx[k]);
  std::vector<std::uint64_t> cells = point_cell;
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  std::vector<std::uint32_t> parent(cells.size());
  std::iota(parent.begin(), parent.end(), 0u);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  const std::uint64_t m21 = (std::uint64_t{1} << 21) - 1;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const std::int64_t x = static_cast<std::int64_t>(cells[c] >> 42), y = static_cast<std::int64_t>((cells[c] >> 21) & m21),
                       z = static_cast<std::int64_t>(cells[c] & m21);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const std::uint64_t k = (static_cast<std::uint64_t>(x + dx) << 42) | (static_cast<std::uint64_t>(y + dy) << 21) |
                                  static_cast<std::uint64_t>(z + dz);
          if (k <= cells[c]) continue;  // each pair once
          const auto it = std::lower_bound(cells.begin(), cells.end(), k);
          if (it != cells.end() && *it == k) {
            const std::uint32_t ra = find(static_cast<std::uint32_t>(c)), rb = find(static_cast<std::uint32_t>(it - cells.begin()));
            if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
          }
        }
  }
  std::vector<std::size_t> count(cells.size(), 0);
  std::vector<float> ylo(cells.size(), std::numeric_limits<float>::infinity()), yhi(cells.size(), -std::numeric_limits<float>::infinity());
  std::vector<std::uint32_t> root(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto c = static_cast<std::uint32_t>(std::lower_bound(cells.begin(), cells.end(), point_cell[k]) - cells.begin());
    root[k] = find(c);
    ++count[root[k]];
    ylo[root[k]] = std::min(ylo[root[k]], P[idx[k]].y());
    yhi[root[k]] = std::max(yhi[root[k]], P[idx[k]].y());
  }
  std::vector<std::uint32_t> out;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto r = root[k];
    if (count[r] >= min_points && static_cast<double>(yhi[r] - ylo[r]) >= min_height) out.push_back(idx[k]);
  }
  return out;
}

float estimateSpacing(const PointCloud& scan) {
  const std::size_t n = scan.size();
  if (n < 2) return 0.f;
  const auto index = points::GridIndex::forRadius(scan.positions, 0.05f);
  const std::size_t samples = std::min<std::size_t>(n, 2000);
  std::vector<float> d;
  d.reserve(samples);
  std::vector<points::Neighbor> nb;
  for (std::size_t k = 0; k < samples; ++k) {
    const std::size_t i = k * n / samples;
    index.knn(scan.positions[i], 2, 0.25f, nb);
    if (nb.size() == 2) d.push_back(std::sqrt(nb[1].dist2));
  }
  if (d.empty()) return 0.f;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace

StaticStructure oracleStaticMask(const PointCloud& scan, const StaticClassSet& classes) {
  if (!scan.hasClasses()) throw InvalidArgument("oracleStaticMask: the scan has no class labels");
  scan.validate("oracleStaticMask: scan");
  StaticStructure s;
  s.oracle_used = true;
  s.is_static.resize(scan.size(), 0);
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (classes.count(scan.class_id[i])) {
      s.is_static[i] = 1;
      ++s.static_points;
    }
  return s;
}

std::vector<std::uint8_t> dynamicMask(const StaticStructure& s) {
  std::vector<std::uint8_t> m(s.is_static.size());
  for (std::size_t i = 0; i < m.size(); ++i) m[i] = s.is_static[i] ? 0 : 1;
  return m;
}

StaticStructure detectStaticStructure(const PointCloud& scan, const StaticParams& params) {
  checkParams(params);
  scan.validate("detectStaticStructure: scan");
  if (const auto bad = firstNonFinite(scan); bad >= 0) {
    std::ostringstream os;
    os << "detectStaticStructure: point " << bad << " is not finite";
    throw InvalidArgument(os.str());
  }
  if (params.oracle_from_labels) {
    log::warn("detectStaticStructure: ORACLE static mask from ground-truth labels (comparison only)");
    return oracleStaticMask(scan, params.oracle_classes);
  }
  StaticStructure s;
  const std::size_t n = scan.size();
  s.is_static.assign(n, 0);
  if (n == 0) return s;
  s.spacing = estimateSpacing(scan);
  if (params.min_component_points > 0) {
    s.min_component_points = params.min_component_points;
  } else {
    const double sp = s.spacing > 0.f ? s.spacing : 0.01;
    s.min_component_points = std::max<std::size_t>(params.min_component_floor,
                                                   static_cast<std::size_t>(params.min_component_area / (sp * sp)));
  }
  Context ctx{scan, params, scan.hasNormals(), std::cos(rad(params.normal_agreement_deg))};
  Rng rng(params.seed);
  const double cos_floor = std::cos(rad(params.floor_max_angle_deg));
  const double sin_agree = std::sin(rad(params.normal_agreement_deg));

  auto markStatic = [&](const std::vector<std::uint32_t>& pts) {
    for (const auto i : pts)
      if (!s.is_static[i]) {
        s.is_static[i] = 1;
        ++s.static_points;
      }
  };
  auto inliersOf = [&](const Plane& pl, const std::vector<std::uint32_t>& cand) {
    std::vector<std::uint32_t> in;
    for (const auto i : cand)
      if (isInlier(ctx, pl, i)) in.push_back(i);
    return in;
  };

  // A horizontal plane among `cand` with a structure-sized piece: its pieces become static and it is
  // written to `out` (inliers = the static points). False when RANSAC finds none or no piece is big enough.
  auto horizontalPlane = [&](const std::vector<std::uint32_t>& cand, Plane& out) {
    Plane pl;
    if (cand.size() < s.min_component_points || !ransac(ctx, cand, Kind::kHorizontal, cos_floor, rng, pl)) return false;
    const auto kept = bigComponents(ctx, inliersOf(pl, cand), s.min_component_points, 0.0);
    if (kept.empty()) return false;
    markStatic(kept);
    pl.inliers = kept.size();
    out = pl;
    return true;
  };

  // Floor.
  {
    std::vector<std::uint32_t> cand;
    for (std::uint32_t i = 0; i < n; ++i)
      if (!ctx.normals || std::abs(scan.normals[i].y()) >= cos_floor) cand.push_back(i);
    if (horizontalPlane(cand, s.floor)) {
      s.has_floor = true;
      s.floor_height = -s.floor.offset / s.floor.normal.y();
    }
  }
  // Walls: one plane at a time on what is left; a plane that yields no wall-sized piece is set aside.
  {
    std::vector<std::uint8_t> tried(n, 0);
    for (int attempt = 0; attempt < params.max_walls + 4 && static_cast<int>(s.walls.size()) < params.max_walls; ++attempt) {
      std::vector<std::uint32_t> cand;
      for (std::uint32_t i = 0; i < n; ++i)
        if (!s.is_static[i] && !tried[i] && (!ctx.normals || std::abs(scan.normals[i].y()) <= sin_agree)) cand.push_back(i);
      if (cand.size() < s.min_component_points) break;
      Plane pl;
      if (!ransac(ctx, cand, Kind::kWall, 0.0, rng, pl)) break;
      const auto in = inliersOf(pl, cand);
      const auto kept = bigComponents(ctx, in, s.min_component_points, params.min_wall_height);
      if (kept.empty()) {
        for (const auto i : in) tried[i] = 1;
        continue;
      }
      markStatic(kept);
      pl.inliers = kept.size();
      s.walls.push_back(pl);
    }
  }
  // Ceiling.
  if (params.detect_ceiling && s.has_floor) {
    std::vector<std::uint32_t> cand;
    for (std::uint32_t i = 0; i < n; ++i) {
      if (s.is_static[i]) continue;
      if (ctx.normals && std::abs(scan.normals[i].y()) < cos_floor) continue;
      if (s.floor.distance(scan.positions[i]) < params.ceiling_min_height) continue;  // lower than floor + min height
      cand.push_back(i);
    }
    s.has_ceiling = horizontalPlane(cand, s.ceiling);
  }
  log::debug("detectStaticStructure: ", s.static_points, " of ", n, " points static (floor ", s.has_floor ? "yes" : "no",
             ", ", s.walls.size(), " walls, ceiling ", s.has_ceiling ? "yes" : "no", "), min component ",
             s.min_component_points, " points");
  return s;
}

}  // namespace rescan::arrange
