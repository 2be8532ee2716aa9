// pairwiseOverlaps (occupancy.h): works on the sorted voxel keys only, so this file needs no OpenVDB header
// and compiles fast.
#include <algorithm>
#include <sstream>
#include <unordered_map>
#include <utility>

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
  const bool dense = n <= 2048;  // a dense n x n count matrix of at most 16 MiB
  std::vector<std::uint32_t> matrix(dense ? n * n : 0, 0u);
  std::unordered_map<std::uint64_t, std::uint32_t> sparse;
  for (std::size_t i = 0; i < inc.size();) {
    std::size_t j = i;
    while (j < inc.size() && inc[j].first == inc[i].first) ++j;
    for (std::size_t p = i; p < j; ++p)
      for (std::size_t q = p + 1; q < j; ++q) {
        const std::uint32_t a = inc[p].second, b = inc[q].second;
        if (groups[a] == groups[b]) continue;
        if (!sides.empty() && sides[a] == sides[b]) continue;
        if (dense)
          ++matrix[static_cast<std::size_t>(a) * n + b];
        else
          ++sparse[(static_cast<std::uint64_t>(a) << 32) | b];
      }
    i = j;
  }
  std::vector<PairOverlap> out;
  if (dense) {
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b)
        if (const std::uint32_t c = matrix[a * n + b]; c > 0)
          out.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b), c});
  } else {
    out.reserve(sparse.size());
    for (const auto& [key, c] : sparse)
      out.push_back({static_cast<std::uint32_t>(key >> 32), static_cast<std::uint32_t>(key & 0xFFFFFFFFu), c});
    std::sort(out.begin(), out.end(), [](const PairOverlap& x, const PairOverlap& y) {
      return x.a != y.a ? x.a < y.a : x.b < y.b;
    });
  }
  return out;
}

}  // namespace rescan::vdb
