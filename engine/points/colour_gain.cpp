// Colour balance between scans; see colour_gain.h.
#include "engine/points/colour_gain.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"

namespace rescan::points {

ColourGain estimateColourGain(const PointCloud& scan, const PointCloud& reference, const ColourGainParams& p) {
  if (!(p.radius > 0.f) || !std::isfinite(p.radius) || p.max_samples == 0 || p.min_pairs == 0 || !(p.max_gain >= 1.f))
    throw InvalidArgument("estimateColourGain: radius must be finite and > 0, max_samples and min_pairs >= 1, max_gain >= 1");
  ColourGain out;
  if (!scan.hasColors() || !reference.hasColors() || scan.empty() || reference.empty()) return out;
  // Every n-th scan point indexed, every n-th reference point looked up in it: the cost is bounded by
  // max_samples on both sides, however large the scan and the model's structure are.
  std::vector<Vec3f> sample;
  std::vector<Rgb> sample_colours;
  const std::size_t scan_stride = std::max<std::size_t>(1, scan.size() / p.max_samples);
  for (std::size_t i = 0; i < scan.size(); i += scan_stride) {
    sample.push_back(scan.positions[i]);
    sample_colours.push_back(scan.colors[i]);
  }
  const auto index = GridIndex::forNearest(sample, p.radius);
  std::array<std::vector<float>, 3> ratios;
  const std::size_t stride = std::max<std::size_t>(1, reference.size() / p.max_samples);
  // The lookups in parallel, each into its own slot (-1: none within the radius); the pairs are then
  // taken in reference order, so the result does not depend on the thread count.
  const std::size_t queries = (reference.size() + stride - 1) / stride;
  std::vector<std::int64_t> match(queries, -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    Neighbor nb;
    for (std::size_t q = r.begin(); q != r.end(); ++q)
      if (index.nearest(reference.positions[q * stride], p.radius, nb)) match[q] = nb.index;
  });
  for (std::size_t q = 0; q < queries; ++q) {
    if (match[q] < 0) continue;
    const std::size_t i = q * stride;
    ++out.pairs;
    const Rgb &a = sample_colours[static_cast<std::size_t>(match[q])], &b = reference.colors[i];
    for (int c = 0; c < 3; ++c)
      if (a[c] >= p.min_channel && b[c] >= p.min_channel) ratios[c].push_back(float(a[c]) / float(b[c]));
  }
  if (out.pairs < p.min_pairs) return out;
  for (int c = 0; c < 3; ++c) {
    auto& r = ratios[c];
    if (r.size() < p.min_pairs) continue;  // a channel too dark to measure keeps gain 1
    std::nth_element(r.begin(), r.begin() + std::ptrdiff_t(r.size() / 2), r.end());
    out.gain[c] = std::clamp(r[r.size() / 2], 1.f / p.max_gain, p.max_gain);
  }
  out.estimated = true;
  return out;
}

void removeColourGain(PointCloud& cloud, const ColourGain& gain) {
  if (!gain.estimated) return;
  for (Rgb& q : cloud.colors)
    for (int c = 0; c < 3; ++c) q[c] = static_cast<std::uint8_t>(std::clamp(std::lround(float(q[c]) / gain.gain[c]), 0L, 255L));
}

}  // namespace rescan::points
