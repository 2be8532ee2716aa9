#pragma once
// Floor cells: the x-z grid (Y up) that footprint tests count in, so that a test reads the same at any scan
// density (cells holding a point, not points).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "engine/core/math.h"

namespace rescan::points {

// The key of the floor cell of side `cell` metres (> 0) holding `p`: floor(x / cell) and floor(z / cell),
// each clamped to the int32 range, packed in 64 bits. Equal keys, same cell.
inline std::uint64_t floorCell(const Vec3f& p, double cell) {
  const auto index = [cell](float v) {
    const double c = std::floor(static_cast<double>(v) / cell);
    return static_cast<std::uint32_t>(static_cast<std::int32_t>(std::clamp(c, -2147483648.0, 2147483647.0)));
  };
  return (static_cast<std::uint64_t>(index(p.x())) << 32) | index(p.z());
}

}  // namespace rescan::points
