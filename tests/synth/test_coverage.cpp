// Consecutive scans of the same room cover the same structure, like real full-room rescans: nearly every
// static point of step k has a point of step k-1 within 5 cm (differences come from occlusion by moved
// furniture, holes and view-dependent spots, not from whole walls missing).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>

#include "engine/io/ply.h"
#include "engine/points/grid_index.h"
#include "engine/synth/dataset_writer.h"

namespace rescan::synth {
namespace {

bool staticClass(std::int32_t c) {
  switch (c) {
    case 1: case 2: case 3: case 8: case 9: case 10: case 11: case 12: return true;  // wall floor cabinet door window bookshelf picture counter
    default: return false;
  }
}

struct Coverage {
  std::map<std::int32_t, std::pair<std::size_t, std::size_t>> per_class;  // class -> (covered, total)
  std::size_t covered = 0, total = 0;
  void add(const Coverage& o) {
    covered += o.covered;
    total += o.total;
    for (const auto& [c, v] : o.per_class) {
      per_class[c].first += v.first;
      per_class[c].second += v.second;
    }
  }
  double fraction() const { return total ? static_cast<double>(covered) / static_cast<double>(total) : 1.0; }
};

// Static-class points of `cur` with a point of `prev` within `radius`.
Coverage staticCoverage(const PointCloud& prev, const PointCloud& cur, float radius = 0.05f) {
  const points::GridIndex index(prev.positions, radius);
  Coverage cov;
  points::Neighbor nb;
  for (std::size_t i = 0; i < cur.size(); ++i) {
    if (!staticClass(cur.class_id[i])) continue;
    const bool hit = index.nearest(cur.positions[i], radius, nb);
    cov.covered += hit;
    ++cov.total;
    auto& pc = cov.per_class[cur.class_id[i]];
    pc.first += hit;
    ++pc.second;
  }
  return cov;
}

void print(const char* what, const Coverage& c) {
  std::printf("%s: static coverage %.3f (%zu points)\n", what, c.fraction(), c.total);
  for (const auto& [cls, v] : c.per_class)
    std::printf("    class %2d  %.3f  (%zu of %zu)\n", cls, static_cast<double>(v.first) / static_cast<double>(std::max<std::size_t>(1, v.second)),
                v.first, v.second);
}

TEST(Coverage, ConsecutiveStepsSeeTheSameStructure) {
  const SyntheticScene s = generateScene(presetSceneParams(Preset::kTiny, 0), 21, "coverage");
  const ScanParams sp = presetScanParams(Preset::kTiny);
  std::vector<PointCloud> scans;
  for (int k = 0; k < static_cast<int>(s.steps.size()); ++k) scans.push_back(scanScene(s, k, sp, 21).cloud);
  for (std::size_t k = 1; k < scans.size(); ++k) {
    const Coverage c = staticCoverage(scans[k - 1], scans[k]);
    print(("step " + std::to_string(k)).c_str(), c);
    EXPECT_GE(c.fraction(), 0.85) << "step " << k;
    ASSERT_TRUE(c.per_class.count(1) && c.per_class.count(2));
    for (std::int32_t cls : {1, 2}) {  // whole walls or floor areas missing would show here first
      const auto& [hit, n] = c.per_class.at(cls);
      EXPECT_GE(static_cast<double>(hit), 0.85 * static_cast<double>(n)) << "class " << cls << " step " << k;
    }
  }
}

}  // namespace
}  // namespace rescan::synth
