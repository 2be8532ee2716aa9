// The only translation unit of rescan_vdb with OpenVDB headers (see occupancy.h).
#include "vdb/arrange/occupancy.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>

#include <algorithm>
#include <mutex>
#include <cmath>
#include <mutex>
#include <sstream>
#include <string>

#include "engine/core/error.h"

namespace rescan::vdb {
namespace {

constexpr std::int64_t kOffset = std::int64_t{1} << 20;
constexpr std::uint64_t kMask21 = (std::uint64_t{1} << 21) - 1;

void initializeOnce() {
  static std::once_flag flag;
  std::call_once(flag, [] { openvdb::initialize(); });
}

void checkVoxel(float voxel, const char* what) {
  if (!(voxel > 0.f) || !std::isfinite(voxel)) {
    std::ostringstream os;
    os << what << ": voxel size must be positive and finite, got " << voxel;
    throw InvalidArgument(os.str());
  }
}

void checkSame(float a, float b, const char* what) {
  if (a != b) {
    std::ostringstream os;
    os << what << ": voxel sizes differ (" << a << " vs " << b << ")";
    throw InvalidArgument(os.str());
  }
}

openvdb::MaskGrid::Ptr makeGrid(float voxel) {
  initializeOnce();
  auto grid = openvdb::MaskGrid::create(false);
  grid->setTransform(openvdb::math::Transform::createLinearTransform(static_cast<double>(voxel)));
  return grid;
}

std::vector<std::uint64_t> keysOfGrid(const openvdb::MaskGrid& grid) {
  std::vector<std::uint64_t> keys;
  keys.reserve(static_cast<std::size_t>(grid.activeVoxelCount()));
  for (auto leaf = grid.tree().cbeginLeaf(); leaf; ++leaf)
    for (auto v = leaf->cbeginValueOn(); v; ++v) {
      const openvdb::Coord c = v.getCoord();
      keys.push_back(packVoxel({c.x(), c.y(), c.z()}));
    }
  std::sort(keys.begin(), keys.end());
  return keys;
}

// Voxel keys of posed points, sorted and unique.
std::vector<std::uint64_t> pointKeys(std::span<const Vec3f> points, float voxel, const Pose& pose, const char* what) {
  std::vector<std::uint64_t> keys;
  keys.reserve(points.size());
  const double inv = 1.0 / static_cast<double>(voxel);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3d p = pose.R * points[i].cast<double>() + pose.t;
    if (!p.allFinite()) {
      std::ostringstream os;
      os << what << ": point " << i << " is not finite";
      throw InvalidArgument(os.str());
    }
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a) {
      const double v = std::floor(p[a] * inv);
      if (!(v > -static_cast<double>(kOffset) && v < static_cast<double>(kOffset - 1))) {
        std::ostringstream os;
        os << what << ": point " << i << " lies beyond 2^20 voxels of the origin (" << p.transpose() << ")";
        throw InvalidArgument(os.str());
      }
      c[a] = static_cast<std::int64_t>(v);
    }
    keys.push_back(packVoxel({static_cast<std::int32_t>(c[0]), static_cast<std::int32_t>(c[1]),
                              static_cast<std::int32_t>(c[2])}));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

}  // namespace

std::uint64_t packVoxel(const VoxelCoord& c) {
  const auto f = [](std::int32_t v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(v) + kOffset) & kMask21; };
  return (f(c.x) << 42) | (f(c.z) << 21) | f(c.y);
}

VoxelCoord unpackVoxel(std::uint64_t key) {
  const auto g = [](std::uint64_t v) { return static_cast<std::int32_t>(static_cast<std::int64_t>(v & kMask21) - kOffset); };
  return {g(key >> 42), g(key), g(key >> 21)};
}

// The sorted keys are the set; the OpenVDB grid of the same voxels is built on first use (contains and
// the topology operations), once, thread-safely: most sets (every candidate's solid and its erosion in the
// arrangement) are only ever read as keys.
struct VoxelSet::Impl {
  float voxel = 0.05f;
  std::vector<std::uint64_t> keys;  // sorted, unique: the set's voxels

  void setKeys(std::vector<std::uint64_t> k) { keys = std::move(k); }
  void setGrid(openvdb::MaskGrid::Ptr g) {
    g->tree().voxelizeActiveTiles(false);  // keys come from leaf voxels: no active tiles may remain
    keys = keysOfGrid(*g);
    std::call_once(built_, [&] { grid_ = std::move(g); });
  }
  const openvdb::MaskGrid& grid() const {
    std::call_once(built_, [&] {
      grid_ = makeGrid(voxel);
      auto acc = grid_->getAccessor();
      for (const std::uint64_t key : keys) {
        const VoxelCoord c = unpackVoxel(key);
        acc.setValueOn(openvdb::Coord(c.x, c.y, c.z));
      }
    });
    return *grid_;
  }

 private:
  mutable std::once_flag built_;
  mutable openvdb::MaskGrid::Ptr grid_;  // same voxels as keys, once built
};

VoxelSet::VoxelSet() : VoxelSet(0.05f) {}

VoxelSet::VoxelSet(float voxel) : impl_(std::make_unique<Impl>()) {
  checkVoxel(voxel, "VoxelSet");
  impl_->voxel = voxel;
}

VoxelSet::~VoxelSet() = default;

VoxelSet::VoxelSet(const VoxelSet& o) : impl_(std::make_unique<Impl>()) {
  impl_->voxel = o.impl_->voxel;
  impl_->keys = o.impl_->keys;
}

VoxelSet& VoxelSet::operator=(const VoxelSet& o) {
  if (this != &o) {
    VoxelSet copy(o);
    *this = std::move(copy);
  }
  return *this;
}

VoxelSet::VoxelSet(VoxelSet&& o) noexcept = default;
VoxelSet& VoxelSet::operator=(VoxelSet&& o) noexcept = default;

VoxelSet VoxelSet::fromPoints(std::span<const Vec3f> points, float voxel, const Pose& pose) {
  VoxelSet s(voxel);
  s.impl_->setKeys(pointKeys(points, voxel, pose, "VoxelSet::fromPoints"));
  return s;
}

VoxelSet VoxelSet::solidFromPoints(std::span<const Vec3f> points, float voxel, const Pose& pose) {
  VoxelSet s(voxel);
  const std::vector<std::uint64_t> surface = pointKeys(points, voxel, pose, "VoxelSet::solidFromPoints");
  std::vector<std::uint64_t> solid;
  solid.reserve(surface.size() * 4);
  // Keys are sorted by (x, z) column, then y: each column is one run from its lowest to its highest voxel.
  for (std::size_t i = 0; i < surface.size();) {
    std::size_t j = i;
    const std::uint64_t column = surface[i] >> 21;
    while (j < surface.size() && (surface[j] >> 21) == column) ++j;
    const std::uint64_t lo = surface[i] & kMask21, hi = surface[j - 1] & kMask21;
    for (std::uint64_t y = lo; y <= hi; ++y) solid.push_back((column << 21) | y);
    i = j;
  }
  s.impl_->setKeys(std::move(solid));
  return s;
}

VoxelSet VoxelSet::fromKeys(std::span<const std::uint64_t> keys, float voxel) {
  VoxelSet s(voxel);
  std::vector<std::uint64_t> k(keys.begin(), keys.end());
  std::sort(k.begin(), k.end());
  k.erase(std::unique(k.begin(), k.end()), k.end());
  s.impl_->setKeys(std::move(k));
  return s;
}

float VoxelSet::voxelSize() const { return impl_->voxel; }
std::size_t VoxelSet::count() const { return impl_->keys.size(); }
double VoxelSet::volume() const {
  const double v = impl_->voxel;
  return static_cast<double>(count()) * v * v * v;
}

bool VoxelSet::contains(const Vec3f& p) const {
  const double inv = 1.0 / static_cast<double>(impl_->voxel);
  if (!p.allFinite()) return false;
  std::int32_t c[3];
  for (int a = 0; a < 3; ++a) {
    const double v = std::floor(static_cast<double>(p[a]) * inv);
    if (!(v > -static_cast<double>(kOffset) && v < static_cast<double>(kOffset - 1))) return false;
    c[a] = static_cast<std::int32_t>(v);
  }
  return impl_->grid().tree().isValueOn(openvdb::Coord(c[0], c[1], c[2]));
}

std::size_t VoxelSet::intersectionCount(const VoxelSet& other) const {
  checkSame(impl_->voxel, other.impl_->voxel, "VoxelSet::intersectionCount");
  auto g = impl_->grid().deepCopy();
  g->topologyIntersection(other.impl_->grid());
  return static_cast<std::size_t>(g->activeVoxelCount());
}

std::size_t VoxelSet::unionCount(const VoxelSet& other) const {
  checkSame(impl_->voxel, other.impl_->voxel, "VoxelSet::unionCount");
  auto g = impl_->grid().deepCopy();
  g->topologyUnion(other.impl_->grid());
  return static_cast<std::size_t>(g->activeVoxelCount());
}

VoxelSet VoxelSet::minus(const VoxelSet& other) const {
  checkSame(impl_->voxel, other.impl_->voxel, "VoxelSet::minus");
  VoxelSet s(impl_->voxel);
  auto g = impl_->grid().deepCopy();
  g->topologyDifference(other.impl_->grid());
  s.impl_->setGrid(g);
  return s;
}

VoxelSet VoxelSet::dilated(int voxels) const {
  if (voxels < 0 || voxels > 64) {
    std::ostringstream os;
    os << "VoxelSet::dilated: voxels must be in 0..64, got " << voxels;
    throw InvalidArgument(os.str());
  }
  VoxelSet s(impl_->voxel);
  auto g = impl_->grid().deepCopy();
  if (voxels > 0) openvdb::tools::dilateActiveValues(g->tree(), voxels, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::PRESERVE_TILES, false);
  s.impl_->setGrid(g);
  return s;
}

VoxelSet VoxelSet::eroded(int voxels) const {
  if (voxels < 0 || voxels > 64) {
    std::ostringstream os;
    os << "VoxelSet::eroded: voxels must be in 0..64, got " << voxels;
    throw InvalidArgument(os.str());
  }
  // On the sorted keys, one face step at a time: a voxel stays when its six face neighbours are in the
  // set (the OpenVDB erosion with NN_FACE, without copying and eroding a grid per call: the arrangement
  // erodes every candidate's solid). y is the key's low field, so y +- 1 are the adjacent keys.
  std::vector<std::uint64_t> cur = impl_->keys, next;
  constexpr std::uint64_t kZ = std::uint64_t{1} << 21, kX = std::uint64_t{1} << 42;
  const auto has = [&](std::uint64_t k) { return std::binary_search(cur.begin(), cur.end(), k); };
  for (int step = 0; step < voxels && !cur.empty(); ++step) {
    next.clear();
    for (std::size_t i = 0; i < cur.size(); ++i) {
      const std::uint64_t k = cur[i];
      const std::uint64_t x = k >> 42, z = (k >> 21) & kMask21, y = k & kMask21;
      if (x == 0 || x == kMask21 || z == 0 || z == kMask21 || y == 0 || y == kMask21) continue;  // edge of the key space
      if (i == 0 || cur[i - 1] != k - 1 || i + 1 == cur.size() || cur[i + 1] != k + 1) continue;
      if (has(k - kZ) && has(k + kZ) && has(k - kX) && has(k + kX)) next.push_back(k);
    }
    cur.swap(next);
  }
  VoxelSet s(impl_->voxel);
  s.impl_->setKeys(std::move(cur));
  return s;
}

std::span<const std::uint64_t> VoxelSet::keys() const { return impl_->keys; }

std::vector<Vec3f> VoxelSet::centers() const {
  std::vector<Vec3f> out;
  out.reserve(impl_->keys.size());
  const double v = impl_->voxel;
  for (const std::uint64_t k : impl_->keys) {
    const VoxelCoord c = unpackVoxel(k);
    out.emplace_back(static_cast<float>((c.x + 0.5) * v), static_cast<float>((c.y + 0.5) * v),
                     static_cast<float>((c.z + 0.5) * v));
  }
  return out;
}

namespace {
std::vector<std::uint32_t> ranks(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  std::vector<std::uint32_t> out;
  // Merge of two sorted arrays: O(|a| + |b|) would be slow for a small object against a large scan, so
  // each key is found by binary search from the previous position: O(|a| log |b|).
  auto from = b.begin();
  for (const std::uint64_t k : a) {
    from = std::lower_bound(from, b.end(), k);
    if (from == b.end()) break;
    if (*from == k) out.push_back(static_cast<std::uint32_t>(from - b.begin()));
  }
  return out;
}
}  // namespace

std::vector<std::uint32_t> VoxelSet::indicesIn(const VoxelSet& base) const {
  checkSame(impl_->voxel, base.impl_->voxel, "VoxelSet::indicesIn");
  return ranks(impl_->keys, base.impl_->keys);
}

std::vector<std::uint32_t> VoxelSet::ranksOfPoints(std::span<const Vec3f> points, const Pose& pose) const {
  return ranks(pointKeys(points, impl_->voxel, pose, "VoxelSet::ranksOfPoints"), impl_->keys);
}

}  // namespace rescan::vdb
