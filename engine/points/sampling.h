#pragma once
// Point subsampling and mesh sampling: the 1, 2, 4, 8 cm point levels every cloud and object is used at
// (docs/stages.md, "Point levels and normals").
#include <cstdint>
#include <vector>

#include "engine/core/mesh.h"
#include "engine/core/point_cloud.h"

namespace rescan::points {

struct PoissonDiskParams {
  float radius = 0.01f;      // metres: no two kept points closer than this
  std::uint64_t seed = 0;    // order in which candidates are tried; same seed, same output
};

// Blue-noise subset of `cloud`: a maximal set of its points with pairwise distance >= radius.
// Returns indices into `cloud`, ascending. Deterministic for (cloud, params) on any thread count.
// Duplicate points: one of them is kept. Throws InvalidArgument for a non-positive radius, a non-finite
// coordinate, or an extent wider than 2^21 radii on an axis. poissonDisk keeps every attribute.
std::vector<std::uint32_t> poissonDiskIndices(const PointCloud& cloud, const PoissonDiskParams& params);
PointCloud poissonDisk(const PointCloud& cloud, const PoissonDiskParams& params);

// The standard levels: 1, 2, 4, 8 cm.
inline constexpr float kLevelRadii[4] = {0.01f, 0.02f, 0.04f, 0.08f};

struct PointLevels {
  float radius[4] = {0.01f, 0.02f, 0.04f, 0.08f};
  PointCloud level[4];  // level[i] is a Poisson-disk subset of the cloud at radius[i]; radius attribute set
};
// All four levels (each coarser level is sampled from the finer one, so level[i+1] is a subset of level[i]).
// Level i uses the priority seed hashIndex(seed, i). Deterministic on any thread count.
PointLevels buildLevels(const PointCloud& cloud, std::uint64_t seed = 0);

struct MeshSampleParams {
  double density = 10000.0;   // points per square metre (1 cm spacing is about 10 000 / m^2)
  std::uint64_t seed = 0;
  std::size_t max_points = 50'000'000;  // InvalidArgument beyond this (absurd density or area)
};

// Area-weighted random points on the triangles. Each point takes the normal of its face (or the
// interpolated vertex normal when the mesh has normals), and colour, class and instance from the
// nearest of its triangle's three vertices. Deterministic for (mesh, params) on any thread count.
// round(area * density) points over the faces of non-zero area (zero-area faces get none); an empty mesh
// gives an empty cloud. Throws InvalidArgument for a bad face index, a non-finite vertex, a non-positive
// density, or more than max_points points.
PointCloud sampleMesh(const TriangleMesh& mesh, const MeshSampleParams& params = {});

}  // namespace rescan::points
