// Coincident points collapsed (distinct.h).
#include "engine/points/distinct.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "engine/core/error.h"

namespace rescan::points {
namespace {

using Key = std::array<std::int64_t, 3>;

std::int64_t cellOf(float v, double inv) {
  const double c = std::floor(static_cast<double>(v) * inv);
  return static_cast<std::int64_t>(std::clamp(c, -9.0e18, 9.0e18));  // finite coordinates: no overflow
}

}  // namespace

DistinctPoints collapseDuplicates(const PointCloud& cloud, const DistinctParams& params) {
  if (!(params.tolerance > 0.f) || !std::isfinite(params.tolerance))
    throw InvalidArgument("collapseDuplicates: tolerance must be finite and > 0, got " + std::to_string(params.tolerance));
  cloud.validate("collapseDuplicates cloud");
  DistinctPoints out;
  const std::size_t n = cloud.size();
  const double inv = 1.0 / static_cast<double>(params.tolerance);
  std::vector<Key> keys(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) keys[i][static_cast<std::size_t>(a)] = cellOf(cloud.positions[i][a], inv);
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  // rep[i]: the first input point of i's cell (the lowest index, first in its sorted run).
  std::vector<std::uint32_t> rep(n);
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint32_t i = order[t];
    rep[i] = (t > 0 && keys[order[t - 1]] == keys[i]) ? rep[order[t - 1]] : i;
  }
  std::vector<std::uint32_t> kept;
  for (std::uint32_t i = 0; i < n; ++i)
    if (rep[i] == i) kept.push_back(i);
  out.collapsed = n - kept.size();
  if (out.collapsed == 0) {
    out.cloud = cloud;
    return out;
  }
  std::vector<std::uint32_t> index_of(n, 0);
  for (std::size_t k = 0; k < kept.size(); ++k) index_of[kept[k]] = static_cast<std::uint32_t>(k);
  out.of.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.of[i] = index_of[rep[i]];
  out.cloud = subset(cloud, kept);
  return out;
}

PointCloud expandLabels(const PointCloud& original, const PointCloud& labelled, const std::vector<std::uint32_t>& of) {
  if (of.empty()) {
    if (labelled.size() != original.size())
      throw InvalidArgument("expandLabels: " + std::to_string(labelled.size()) + " labelled points for " +
                            std::to_string(original.size()));
    return labelled;
  }
  if (of.size() != original.size())
    throw InvalidArgument("expandLabels: map of " + std::to_string(of.size()) + " for " + std::to_string(original.size()) + " points");
  PointCloud out = original;
  out.class_id.assign(original.size(), 0);
  out.instance_id.assign(original.size(), kNoInstance);
  for (std::size_t i = 0; i < of.size(); ++i) {
    if (of[i] >= labelled.size())
      throw InvalidArgument("expandLabels: representative " + std::to_string(of[i]) + " outside " +
                            std::to_string(labelled.size()) + " labelled points");
    if (labelled.hasClasses()) out.class_id[i] = labelled.class_id[of[i]];
    if (labelled.hasInstances()) out.instance_id[i] = labelled.instance_id[of[i]];
  }
  return out;
}

}  // namespace rescan::points
