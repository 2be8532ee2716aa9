#pragma once
// Private to engine/io's PLY reader: the vertex element mapped onto a PointCloud. planVertex picks the
// property of every attribute (positions, normals, colours, radius, class, instance and their other
// spellings, ply.h), VertexSink points at the cloud's arrays, the readers decode the rows (fixed-size
// binary rows column by column, every other layout row by row) with range-checked casts, and
// finishVertices checks finiteness, maps the instance conventions to kNoInstance and rotates Z-up input.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/io/ply.h"
#include "engine/io/ply_layout.h"
#include "engine/io/ply_sources.h"

namespace rescan::io::detail {

// The vertex attributes, in PointCloud terms.
enum Slot : std::uint8_t { kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kRadius, kClass, kInstance, kNumSlots };
// kRescan (instance_idx): 1024 or negative = no instance; kObjectId (objectId, instance): 0 = no instance.
enum class InstanceConvention { kRescan, kObjectId };

// Which property feeds which attribute.
struct VertexPlan {
  std::array<int, kNumSlots> prop;         // property index per slot, -1 when absent
  std::vector<int> slot_of_prop;           // slot per property, -1 when skipped
  InstanceConvention instance = InstanceConvention::kRescan;
  bool has(int slot) const { return prop[static_cast<std::size_t>(slot)] >= 0; }
};

// Throws IoError for a missing x/y/z, a partial normal or colour triple, a list where a scalar is
// expected, and (params.require_labels) missing class or instance properties.
VertexPlan planVertex(const Elem& v, const std::string& path, const PlyReadParams& params);

// Destination arrays of the vertex element.
struct VertexSink {
  float* f[kNumSlots] = {};
  std::uint8_t* u8[kNumSlots] = {};
  std::int32_t* i32[kNumSlots] = {};
  std::size_t stride[kNumSlots] = {};

  // Sizes the cloud's arrays of the attributes the plan has to n points and points at them.
  VertexSink(PointCloud& c, const VertexPlan& plan, std::size_t n);
  void set(int slot, float* p, std::size_t s);
};

// Fixed-size binary vertex rows: columns decoded with type-specialised loops, in cache-sized blocks.
void readVerticesFixed(BinarySource& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                       const std::string& path);
// Row by row: ascii, or binary rows with list properties (skipped).
void readVerticesGeneric(BinarySource& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                         const std::string& path);
void readVerticesGeneric(AsciiSource& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                         const std::string& path);

// After reading: finite positions, normals and radii (IoError otherwise), instance ids of the file's
// convention mapped to kNoInstance, then params.frame applied (Z-up rotation, scale).
void finishVertices(PointCloud& c, const VertexPlan& plan, const PlyReadParams& params, const std::string& path);

}  // namespace rescan::io::detail
