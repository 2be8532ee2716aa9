#include "engine/arrange/energy.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/core/error.h"

namespace rescan::arrange {

double hysteresisScore(const Vec3d& now, const Vec3d* before, double diagonal, const HysteresisParams& p) {
  if (!(p.h >= 0.0 && p.h <= 1.0) || !(p.novel >= 0.0 && p.novel <= 1.0)) {
    std::ostringstream os;
    os << "hysteresisScore: h and novel must be in [0, 1], got " << p.h << ", " << p.novel;
    throw InvalidArgument(os.str());
  }
  if (!before) return p.novel;
  double sigma = p.sigma;
  if (p.variant == HysteresisVariant::kReference) {
    if (!(diagonal > 0.0) || !(p.reference_k > 0.0)) {
      std::ostringstream os;
      os << "hysteresisScore: reference variant needs diagonal > 0 and reference_k > 0, got " << diagonal << ", "
         << p.reference_k;
      throw InvalidArgument(os.str());
    }
    sigma = p.reference_k / diagonal;
  }
  if (!(sigma > 0.0) || !std::isfinite(sigma)) {
    std::ostringstream os;
    os << "hysteresisScore: sigma must be positive and finite, got " << sigma;
    throw InvalidArgument(os.str());
  }
  const double d2 = (now - *before).squaredNorm();
  return p.h + (1.0 - p.h) * std::exp(-d2 / (2.0 * sigma * sigma));
}

double overlapFraction(std::size_t overlap, std::size_t count_a, std::size_t count_b) {
  const std::size_t m = std::min(count_a, count_b);
  if (m == 0) return 0.0;
  return std::min(1.0, static_cast<double>(overlap) / static_cast<double>(m));
}

double interpenetration(std::size_t eroded_a_in_b, std::size_t eroded_a, std::size_t a_in_eroded_b, std::size_t a) {
  if (eroded_a > 0) return std::min(1.0, static_cast<double>(eroded_a_in_b) / static_cast<double>(eroded_a));
  if (a > 0) return std::min(1.0, static_cast<double>(a_in_eroded_b) / static_cast<double>(a));
  return 0.0;
}

ShapeStats shapeStats(const PointCloud& g) {
  ShapeStats s;
  if (g.empty()) return s;
  Aabb box;
  for (const auto& p : g.positions) {
    s.centroid += p.cast<double>();
    box.extend(p);
  }
  s.centroid /= static_cast<double>(g.size());
  for (const auto& p : g.positions) {
    const Vec3d d = p.cast<double>() - s.centroid;
    s.covariance += d * d.transpose();
  }
  s.covariance /= static_cast<double>(g.size());
  s.diagonal = static_cast<double>(box.size().norm());
  return s;
}

double mahalanobisOverlap(const ShapeStats& a, const Pose& pa, const ShapeStats& b, const Pose& pb,
                          const IntersectionParams& p) {
  if (!(p.mahalanobis_sigma > 0.0) || !(p.covariance_floor > 0.0)) {
    std::ostringstream os;
    os << "mahalanobisOverlap: sigma and covariance_floor must be positive, got " << p.mahalanobis_sigma << ", "
       << p.covariance_floor;
    throw InvalidArgument(os.str());
  }
  const Vec3d ca = pa.R * a.centroid + pa.t, cb = pb.R * b.centroid + pb.t;
  const Vec3d m = 0.5 * (ca + cb);
  const auto dm = [&](const Vec3d& c, const ShapeStats& s, const Pose& pose) {
    const Mat3d cov = pose.R * s.covariance * pose.R.transpose() + p.covariance_floor * Mat3d::Identity();
    const Vec3d d = m - c;
    return std::sqrt(std::max(0.0, d.dot(cov.inverse() * d)));
  };
  const double sd = 0.5 * (dm(ca, a, pa) + dm(cb, b, pb));
  return std::exp(-sd * sd / (2.0 * p.mahalanobis_sigma * p.mahalanobis_sigma));
}

double combineTerms(const Terms& t, const Weights& w, const TermSwitches& on) {
  for (const double v : {w.coverage, w.geometry, w.intersection, w.hysteresis})
    if (!(v >= 0.0) || !std::isfinite(v)) {
      std::ostringstream os;
      os << "combineTerms: weights must be non-negative and finite, got " << v;
      throw InvalidArgument(os.str());
    }
  double sum = 0.0, wsum = 0.0;
  if (on.coverage) sum += w.coverage * t.coverage, wsum += w.coverage;
  if (on.geometry) sum += w.geometry * t.geometry, wsum += w.geometry;
  if (on.intersection) sum += w.intersection * t.intersection, wsum += w.intersection;
  if (on.hysteresis) sum += w.hysteresis * t.hysteresis, wsum += w.hysteresis;
  if (!(wsum > 0.0)) throw InvalidArgument("combineTerms: the enabled terms' weights sum to zero");
  return sum / wsum;
}

}  // namespace rescan::arrange
