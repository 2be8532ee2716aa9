// The vertex element of the PLY reader (ply_vertex.h).
#include "engine/io/ply_vertex.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string_view>
#include <type_traits>

#include "engine/core/math.h"
#include "engine/io/ply_text.h"
#include "engine/io/ply_types.h"

namespace rescan::io::detail {
namespace {

// ---- value conversions (shared by the fast and generic paths) ------------------------------------------
// Each returns false when the value does not fit the destination; nothing is cast out of range.

template <typename T>
inline bool convert(T v, float& out) {
  if constexpr (std::is_same_v<T, double>) {
    if (std::isfinite(v) && std::fabs(v) > static_cast<double>(std::numeric_limits<float>::max())) return false;
  }
  out = static_cast<float>(v);
  return true;
}

template <typename T>
inline bool convert(T v, std::uint8_t& out) {
  if constexpr (std::is_floating_point_v<T>) {
    if (!(v >= T(0) && v <= T(255))) return false;  // NaN fails too
  } else {
    if constexpr (std::numeric_limits<T>::min() < 0) {
      if (v < 0) return false;
    }
    if constexpr (std::numeric_limits<T>::max() > 255) {
      if (v > T(255)) return false;
    }
  }
  out = static_cast<std::uint8_t>(v);
  return true;
}

template <typename T>
inline bool convert(T v, std::int32_t& out) {
  if constexpr (std::is_floating_point_v<T>) {
    const double d = static_cast<double>(v);
    if (!(d >= -2147483648.0 && d <= 2147483647.0)) return false;
    out = static_cast<std::int32_t>(d);
  } else if constexpr (std::is_same_v<T, std::uint32_t>) {
    if (v > static_cast<std::uint32_t>(std::numeric_limits<std::int32_t>::max())) return false;
    out = static_cast<std::int32_t>(v);
  } else {
    out = static_cast<std::int32_t>(v);
  }
  return true;
}

// Decodes one column of `n` fixed-size rows; returns the index of the first value that does not fit
// (n when all fit).
template <typename T, bool Swap, typename D>
std::size_t decodeColumn(const char* src, std::size_t stride, std::size_t n, D* out, std::size_t out_stride) {
  for (std::size_t i = 0; i < n; ++i)
    if (!convert(load<T, Swap>(src + i * stride), out[i * out_stride])) [[unlikely]]
      return i;
  return n;
}

template <typename D, bool Swap>
std::size_t decodeTyped(PlyType t, const char* src, std::size_t stride, std::size_t n, D* out, std::size_t os) {
  switch (t) {
    case PlyType::kInt8: return decodeColumn<std::int8_t, false>(src, stride, n, out, os);
    case PlyType::kUint8: return decodeColumn<std::uint8_t, false>(src, stride, n, out, os);
    case PlyType::kInt16: return decodeColumn<std::int16_t, Swap>(src, stride, n, out, os);
    case PlyType::kUint16: return decodeColumn<std::uint16_t, Swap>(src, stride, n, out, os);
    case PlyType::kInt32: return decodeColumn<std::int32_t, Swap>(src, stride, n, out, os);
    case PlyType::kUint32: return decodeColumn<std::uint32_t, Swap>(src, stride, n, out, os);
    case PlyType::kFloat32: return decodeColumn<float, Swap>(src, stride, n, out, os);
    case PlyType::kFloat64: return decodeColumn<double, Swap>(src, stride, n, out, os);
  }
  return n;
}

template <typename D>
std::size_t decodeAny(PlyType t, bool swap, const char* src, std::size_t stride, std::size_t n, D* out,
                      std::size_t os) {
  return swap ? decodeTyped<D, true>(t, src, stride, n, out, os) : decodeTyped<D, false>(t, src, stride, n, out, os);
}

enum class DstKind { kFloat, kU8, kI32 };

DstKind dstKind(int slot) {
  if (slot == kRed || slot == kGreen || slot == kBlue) return DstKind::kU8;
  if (slot == kClass || slot == kInstance) return DstKind::kI32;
  return DstKind::kFloat;
}

[[noreturn]] void badVertexValue(const std::string& path, std::uint64_t row, std::string_view prop, int slot,
                                 double v) {
  const std::string head = "vertex " + num(row) + ": property " + quote(prop) + " value " + num(v);
  switch (dstKind(slot)) {
    case DstKind::kFloat: fail(path, head + " is out of float range");
    case DstKind::kU8: fail(path, head + " is not a colour value in 0..255");
    case DstKind::kI32: fail(path, head + " does not fit a 32-bit integer");
  }
  fail(path, head + " is invalid");
}

// Stores one generic (double) value into its slot, with the same checks as the fast path.
inline void storeValue(const VertexSink& sink, int slot, std::uint64_t row, double v, const std::string& path,
                       std::string_view prop) {
  const std::size_t i = static_cast<std::size_t>(row) * sink.stride[slot];
  bool ok = true;
  switch (dstKind(slot)) {
    case DstKind::kFloat: ok = convert(v, sink.f[slot][i]); break;
    case DstKind::kU8: ok = convert(v, sink.u8[slot][i]); break;
    case DstKind::kI32: ok = convert(v, sink.i32[slot][i]); break;
  }
  if (!ok) badVertexValue(path, row, prop, slot, v);
}

template <class Src>
void readVerticesRows(Src& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                      const std::string& path) {
  forEachRowProperty(src, e, [&](std::uint64_t row, std::size_t i, const Prop& p, Ctx& c) {
    if (p.is_list) {
      src.skipList(p, src.listCount(p, c), c);
      return;
    }
    const double v = src.scalar(p.type, c);
    if (plan.slot_of_prop[i] >= 0) storeValue(sink, plan.slot_of_prop[i], row, v, path, p.name);
  });
}

}  // namespace

VertexPlan planVertex(const Elem& v, const std::string& path, const PlyReadParams& params) {
  VertexPlan plan;
  plan.prop.fill(-1);
  plan.slot_of_prop.assign(v.props.size(), -1);
  auto find = [&](std::string_view name) -> int {
    for (std::size_t i = 0; i < v.props.size(); ++i)
      if (v.props[i].name == name) return static_cast<int>(i);
    return -1;
  };
  auto assign = [&](int slot, int index) {
    if (index < 0) return;
    if (v.props[static_cast<std::size_t>(index)].is_list)
      fail(path, "vertex property " + quote(v.props[static_cast<std::size_t>(index)].name) +
                     " is a list, expected a scalar");
    plan.prop[static_cast<std::size_t>(slot)] = index;
    plan.slot_of_prop[static_cast<std::size_t>(index)] = slot;
  };
  // Picks the first spelling family with any member present; all three members are then required.
  auto assignTriple = [&](int first_slot, std::initializer_list<std::array<std::string_view, 3>> families,
                          const char* what) {
    for (const auto& fam : families) {
      const std::array<int, 3> idx{find(fam[0]), find(fam[1]), find(fam[2])};
      const int present = (idx[0] >= 0) + (idx[1] >= 0) + (idx[2] >= 0);
      if (present == 0) continue;
      if (present != 3)
        fail(path, std::string("vertex element has only some of the ") + what + " properties " +
                       std::string(fam[0]) + "/" + std::string(fam[1]) + "/" + std::string(fam[2]));
      for (int k = 0; k < 3; ++k) assign(first_slot + k, idx[static_cast<std::size_t>(k)]);
      return;
    }
  };
  for (const char* n : {"x", "y", "z"})
    if (find(n) < 0) fail(path, std::string("vertex element has no '") + n + "' property");
  assignTriple(kX, {{"x", "y", "z"}}, "position");
  assignTriple(kNx, {{"nx", "ny", "nz"}}, "normal");
  assignTriple(kRed, {{"red", "green", "blue"}, {"r", "g", "b"}, {"diffuse_red", "diffuse_green", "diffuse_blue"}},
               "colour");
  assign(kRadius, find("radius"));
  for (const char* n : {"class_idx", "NYU40", "label"}) {
    const int i = find(n);
    if (i >= 0) {
      assign(kClass, i);
      break;
    }
  }
  for (const char* n : {"instance_idx", "objectId", "instance"}) {
    const int i = find(n);
    if (i >= 0) {
      assign(kInstance, i);
      plan.instance = std::string_view(n) == "instance_idx" ? InstanceConvention::kRescan : InstanceConvention::kObjectId;
      break;
    }
  }
  if (params.require_labels && !plan.has(kClass))
    fail(path, "no class property (class_idx, NYU40 or label) and labels are required");
  if (params.require_labels && !plan.has(kInstance))
    fail(path, "no instance property (instance_idx, objectId or instance) and labels are required");
  return plan;
}

VertexSink::VertexSink(PointCloud& c, const VertexPlan& plan, std::size_t n) {
  c.positions.resize(n);
  float* pos = c.positions.empty() ? nullptr : c.positions.data()->data();
  for (int k = 0; k < 3; ++k) set(kX + k, pos ? pos + k : nullptr, 3);
  if (plan.has(kNx)) {
    c.normals.resize(n);
    float* nrm = c.normals.empty() ? nullptr : c.normals.data()->data();
    for (int k = 0; k < 3; ++k) set(kNx + k, nrm ? nrm + k : nullptr, 3);
  }
  if (plan.has(kRed)) {
    c.colors.resize(n);
    std::uint8_t* col = c.colors.empty() ? nullptr : c.colors.data()->data();
    for (int k = 0; k < 3; ++k) u8[kRed + k] = col ? col + k : nullptr, stride[kRed + k] = 3;
  }
  if (plan.has(kRadius)) {
    c.radius.resize(n);
    set(kRadius, c.radius.data(), 1);
  }
  if (plan.has(kClass)) {
    c.class_id.resize(n);
    i32[kClass] = c.class_id.data();
    stride[kClass] = 1;
  }
  if (plan.has(kInstance)) {
    c.instance_id.resize(n);
    i32[kInstance] = c.instance_id.data();
    stride[kInstance] = 1;
  }
}

void VertexSink::set(int slot, float* p, std::size_t s) {
  f[slot] = p;
  stride[slot] = s;
}

void readVerticesFixed(BinarySource& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                       const std::string& path) {
  struct Column {
    int slot;
    PlyType type;
    std::size_t offset;
  };
  std::vector<Column> cols;
  std::size_t off = 0;
  for (std::size_t i = 0; i < e.props.size(); ++i) {
    if (plan.slot_of_prop[i] >= 0) cols.push_back({plan.slot_of_prop[i], e.props[i].type, off});
    off += typeSize(e.props[i].type);
  }
  const auto n = static_cast<std::size_t>(e.count);
  const auto stride = static_cast<std::size_t>(e.row_size);
  const char* base = src.here();
  const bool swap = src.swap();
  constexpr std::size_t kBlock = 4096;
  for (std::size_t b = 0; b < n; b += kBlock) {
    const std::size_t m = std::min(kBlock, n - b);
    const char* rows = base + b * stride;
    for (const Column& c : cols) {
      const std::size_t s = sink.stride[c.slot];
      std::size_t bad = m;
      switch (dstKind(c.slot)) {
        case DstKind::kFloat: bad = decodeAny(c.type, swap, rows + c.offset, stride, m, sink.f[c.slot] + b * s, s); break;
        case DstKind::kU8: bad = decodeAny(c.type, swap, rows + c.offset, stride, m, sink.u8[c.slot] + b * s, s); break;
        case DstKind::kI32: bad = decodeAny(c.type, swap, rows + c.offset, stride, m, sink.i32[c.slot] + b * s, s); break;
      }
      if (bad < m)
        badVertexValue(path, b + bad, e.props[static_cast<std::size_t>(plan.prop[static_cast<std::size_t>(c.slot)])].name,
                       c.slot, loadAsDouble(c.type, swap, rows + bad * stride + c.offset));
    }
  }
  src.advance(static_cast<std::uint64_t>(n) * stride);
}

void readVerticesGeneric(BinarySource& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                         const std::string& path) {
  readVerticesRows(src, e, plan, sink, path);
}

void readVerticesGeneric(AsciiSource& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                         const std::string& path) {
  readVerticesRows(src, e, plan, sink, path);
}

void finishVertices(PointCloud& c, const VertexPlan& plan, const PlyReadParams& params, const std::string& path) {
  for (std::size_t i = 0; i < c.positions.size(); ++i) {
    const Vec3f& p = c.positions[i];
    if (!p.allFinite())
      fail(path, "vertex " + num(static_cast<std::uint64_t>(i)) + " has a non-finite coordinate (" + num(p.x()) +
                     ", " + num(p.y()) + ", " + num(p.z()) + ")");
  }
  for (std::size_t i = 0; i < c.normals.size(); ++i)
    if (!c.normals[i].allFinite()) fail(path, "vertex " + num(static_cast<std::uint64_t>(i)) + " has a non-finite normal");
  for (std::size_t i = 0; i < c.radius.size(); ++i)
    if (!std::isfinite(c.radius[i])) fail(path, "vertex " + num(static_cast<std::uint64_t>(i)) + " has a non-finite radius");
  if (plan.instance == InstanceConvention::kRescan) {
    for (auto& id : c.instance_id)
      if (id == kPlyNoInstance || id < 0) id = kNoInstance;
  } else {
    for (auto& id : c.instance_id)
      if (id == 0) id = kNoInstance;
  }
  if (params.frame.z_up) {
    const Pose r = zUpToYUp();
    for (auto& p : c.positions) p = r.apply(p);
    for (auto& n : c.normals) n = r.rotate(n);
  }
  if (params.frame.scale != 1.0) {
    const float s = static_cast<float>(params.frame.scale);
    for (auto& p : c.positions) p *= s;
    for (auto& r : c.radius) r *= s;
  }
}

}  // namespace rescan::io::detail
