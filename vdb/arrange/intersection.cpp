// pairwiseOverlaps (occupancy.h): works on the sorted voxel keys only, so this file needs no OpenVDB header
// and compiles fast.
#include <algorithm>
#include <sstream>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine/core/error.h"
#include "vdb/arrange/occupancy.h"

namespace rescan::vdb {

std::vector<PairOverlap> pairwiseOverlaps(std::span<const VoxelSet> sets, std::span<const std::int32_t> groups,
                                         std::span<const std::uint8_t> sides) {
  if (sets.size() != groups.size()) {
    std::ostringstream os;
    os << "pairwiseOverlaps: " << sets.size() << " sets but " << groups.size() << " groups";
    throw InvalidArgument(os.str());
  }
  if (!sides.empty() && sides.size() != sets.size()) {
    std::ostringstream os;
    os << "pairwiseOverlaps: " << sets.size() << " sets but " << sides.size() << " sides";
    throw InvalidArgument(os.str());
  }
  if (sets.size() >= (std::size_t{1} << 31)) throw InvalidArgument("pairwiseOverlaps: too many sets");
  if (sets.empty()) return {};
  const float voxel = sets[0].voxelSize();
  std::size_t total = 0;
  for (const VoxelSet& s : sets) {
    if (s.voxelSize() != voxel) {
      std::ostringstream os;
      os << "pairwiseOverlaps: voxel sizes differ (" << voxel << " vs " << s.voxelSize() << ")";
      throw InvalidArgument(os.str());
    }
    total += s.count();
  }
  // Every (voxel key, set index) incidence, sorted by key, then set index.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> inc;
  inc.reserve(total);
  for (std::size_t i = 0; i < sets.size(); ++i)
    for (const std::uint64_t k : sets[i].keys()) inc.emplace_back(k, static_cast<std::uint32_t>(i));
  std::sort(inc.begin(), inc.end());

  const std::size_t n = sets.size();
  // The runs of one key (the sets sharing a voxel), and each set's runs (CSR, ascending): every set then
  // counts its overlaps with the sets above it in a scratch row of its own. Memory stays linear in the
  // incidences (an n x n count matrix was 12 MiB for 1 800 candidate poses).
  std::vector<std::uint32_t> run_start;
  std::vector<std::uint32_t> set_start(n + 1, 0), set_runs(inc.size());
  for (std::size_t p = 0; p < inc.size(); ++p) {
    if (p == 0 || inc[p].first != inc[p - 1].first) run_start.push_back(static_cast<std::uint32_t>(p));
    ++set_start[inc[p].second + 1];
  }
  run_start.push_back(static_cast<std::uint32_t>(inc.size()));
  for (std::size_t a = 0; a < n; ++a) set_start[a + 1] += set_start[a];
  {
    std::vector<std::uint32_t> fill(set_start.begin(), set_start.end() - 1);
    for (std::uint32_t r = 0; r + 1 < run_start.size(); ++r)
      for (std::uint32_t p = run_start[r]; p < run_start[r + 1]; ++p) set_runs[fill[inc[p].second]++] = r;
  }
  // Each set's row in parallel, into its own slot; concatenated in set order.
  std::vector<std::vector<PairOverlap>> rows(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 16), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<std::uint32_t> count(n, 0u), touched;
    for (std::size_t a = range.begin(); a != range.end(); ++a) {
      touched.clear();
      for (std::uint32_t k = set_start[a]; k < set_start[a + 1]; ++k) {
        const std::uint32_t r = set_runs[k];
        for (std::uint32_t p = run_start[r]; p < run_start[r + 1]; ++p) {
          const std::uint32_t b = inc[p].second;
          if (b <= a || groups[a] == groups[b]) continue;
          if (!sides.empty() && sides[a] == sides[b]) continue;
          if (count[b]++ == 0) touched.push_back(b);
        }
      }
      std::sort(touched.begin(), touched.end());
      rows[a].reserve(touched.size());
      for (const std::uint32_t b : touched) {
        rows[a].push_back({static_cast<std::uint32_t>(a), b, count[b]});
        count[b] = 0;
      }
    }
  });
  std::size_t pairs = 0;
  for (const auto& r : rows) pairs += r.size();
  std::vector<PairOverlap> out;
  out.reserve(pairs);
  for (const auto& r : rows) out.insert(out.end(), r.begin(), r.end());
  return out;
}

}  // namespace rescan::vdb
