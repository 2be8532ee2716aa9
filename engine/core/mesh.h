#pragma once
// TriangleMesh: indexed triangles with optional per-vertex attributes (same conventions as PointCloud).
#include <array>
#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"

namespace rescan {

struct TriangleMesh {
  PointCloud vertices;                              // per-vertex positions and optional attributes
  std::vector<std::array<std::uint32_t, 3>> faces;  // counter-clockwise seen from outside

  bool empty() const { return faces.empty(); }
  // Throws InvalidArgument when a face index is out of range or vertex attributes are inconsistent.
  void validate(const std::string& what = "TriangleMesh") const;
  // Sum of triangle areas in square metres.
  double area() const;
};

TriangleMesh transformed(const TriangleMesh& mesh, const Pose& pose);

}  // namespace rescan
