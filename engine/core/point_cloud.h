#pragma once
// PointCloud: a structure of arrays. `positions` is always present; every other attribute is either
// empty (absent) or has exactly one entry per point. Labels follow the NYU40 / Rescan conventions:
// class_id 0 = unlabelled, instance_id kNoInstance = no instance (written as 1024 in PLY files).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/core/math.h"

namespace rescan {

inline constexpr std::int32_t kNoInstance = -1;
inline constexpr std::int32_t kPlyNoInstance = 1024;  // the Rescan dataset's "no instance" value

struct PointCloud {
  std::vector<Vec3f> positions;            // metres
  std::vector<Vec3f> normals;              // unit length, or empty
  std::vector<Rgb> colors;                 // 0..255, or empty
  std::vector<float> radius;               // metres (splat radius / sampling spacing), or empty
  std::vector<std::int32_t> class_id;      // NYU40 id (0 = unlabelled), or empty
  std::vector<std::int32_t> instance_id;   // instance / object uid (kNoInstance = none), or empty

  bool operator==(const PointCloud&) const = default;  // exact, attribute by attribute

  std::size_t size() const { return positions.size(); }
  bool empty() const { return positions.empty(); }
  bool hasNormals() const { return !normals.empty(); }
  bool hasColors() const { return !colors.empty(); }
  bool hasRadius() const { return !radius.empty(); }
  bool hasClasses() const { return !class_id.empty(); }
  bool hasInstances() const { return !instance_id.empty(); }

  // Throws InvalidArgument naming `what` when an attribute's size differs from positions.size().
  void validate(const std::string& what = "PointCloud") const;
  void reserve(std::size_t n);
  // Appends point i of `other`; attributes present here must be present there.
  void appendFrom(const PointCloud& other, std::size_t i);
  // Removes every attribute except positions.
  void clearAttributes();
};

Aabb bounds(const PointCloud& cloud);

// The points at `indices`, all attributes kept, in the given order. Throws InvalidArgument on a bad index.
PointCloud subset(const PointCloud& cloud, std::span<const std::uint32_t> indices);

// Positions and normals mapped by `pose`; other attributes copied.
PointCloud transformed(const PointCloud& cloud, const Pose& pose);

// Every point of `a`, then every point of `b`. The result keeps the attributes both have (an attribute
// present in only one is dropped); when either is empty the other is returned whole.
PointCloud concatenate(const PointCloud& a, const PointCloud& b);

// Index of the first non-finite coordinate, or -1 when all are finite.
std::int64_t firstNonFinite(const PointCloud& cloud);

}  // namespace rescan
