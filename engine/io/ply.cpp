// PLY reader (BRIEF section 3): header parsing, a fast column decoder for fixed-size binary vertex rows,
// a generic row walker for ascii and for rows with list properties, and face triangulation.
//
// Hardening: the whole file is in memory and every read is bounds-checked. Before anything is allocated
// for an element, its declared row count times the smallest possible row size is compared with the bytes
// left, so no allocation is larger than the file can justify. Every failure is an IoError whose message
// starts with the path and fits on one line.
#include "engine/io/ply.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/math.h"
#include "engine/io/ply_types.h"

namespace rescan::io {

const PlyElement* PlyHeader::find(std::string_view element) const {
  for (const auto& e : elements)
    if (e.name == element) return &e;
  return nullptr;
}

namespace {

using detail::PlyType;

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw IoError(path + ": " + what); }

// A token from the file, quoted for a one-line message: non-printable bytes become '?', long ones are cut.
std::string quote(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (s.size() > kMax) out += "...";
  return out + "'";
}

std::string num(double v) {
  if (v == std::floor(v) && std::fabs(v) < 9007199254740992.0) return std::to_string(static_cast<std::int64_t>(v));
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string num(std::uint64_t v) { return std::to_string(v); }

// a * b <= limit, without overflow.
bool productFits(std::uint64_t a, std::uint64_t b, std::uint64_t limit) { return b == 0 || a <= limit / b; }
std::string productString(std::uint64_t a, std::uint64_t b) {
  std::uint64_t p;
  if (__builtin_mul_overflow(a, b, &p)) return "more than " + num(std::numeric_limits<std::uint64_t>::max());
  return num(p);
}

bool isSep(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

void splitTokens(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSep(line[i])) ++i;
    const std::size_t b = i;
    while (i < line.size() && !isSep(line[i])) ++i;
    if (i > b) out.push_back(line.substr(b, i - b));
  }
}

std::optional<std::uint64_t> parseCount(std::string_view s) {
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

// ---- compiled element layout ------------------------------------------------------------------------

struct Prop {
  std::string_view name;
  PlyType type = PlyType::kUint8;  // scalar type, or item type of a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

struct Elem {
  std::string_view name;
  std::uint64_t count = 0;
  std::vector<Prop> props;
  bool fixed = true;            // no list properties: every row has row_size bytes
  std::uint64_t row_size = 0;   // binary bytes per row when fixed
  std::uint64_t min_row = 0;    // smallest possible binary row (lists empty)
};

Elem compile(const PlyElement& e) {
  Elem out;
  out.name = e.name;
  out.count = e.count;
  for (const auto& p : e.properties) {
    Prop q;
    q.name = p.name;
    q.type = *detail::parseType(p.type);  // validated by the header parser
    q.is_list = p.is_list;
    if (p.is_list) {
      q.count_type = *detail::parseType(p.count_type);
      out.fixed = false;
      out.min_row += detail::typeSize(q.count_type);
    } else {
      out.row_size += detail::typeSize(q.type);
      out.min_row += detail::typeSize(q.type);
    }
    out.props.push_back(q);
  }
  if (!out.fixed) out.row_size = 0;
  return out;
}

// Where an error happened, for messages.
struct Ctx {
  std::string_view element;
  std::uint64_t row = 0;
  std::uint64_t rows = 0;
  std::string_view prop;
};

std::string rowName(const Ctx& c) {
  if (c.element == "vertex" || c.element == "face") return std::string(c.element) + " " + num(c.row);
  return "element " + quote(c.element) + " row " + num(c.row);
}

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
    if (!convert(detail::load<T, Swap>(src + i * stride), out[i * out_stride])) [[unlikely]]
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

// ---- vertex layout ------------------------------------------------------------------------------------

enum Slot : std::uint8_t { kX, kY, kZ, kNx, kNy, kNz, kRed, kGreen, kBlue, kRadius, kClass, kInstance, kNumSlots };
enum class InstanceConvention { kRescan, kObjectId };
enum class DstKind { kFloat, kU8, kI32 };

DstKind dstKind(int slot) {
  if (slot == kRed || slot == kGreen || slot == kBlue) return DstKind::kU8;
  if (slot == kClass || slot == kInstance) return DstKind::kI32;
  return DstKind::kFloat;
}

struct VertexPlan {
  std::array<int, kNumSlots> prop;         // property index per slot, -1 when absent
  std::vector<int> slot_of_prop;           // slot per property, -1 when skipped
  InstanceConvention instance = InstanceConvention::kRescan;
  bool has(int slot) const { return prop[static_cast<std::size_t>(slot)] >= 0; }
};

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

// Destination arrays of the vertex element.
struct VertexSink {
  float* f[kNumSlots] = {};
  std::uint8_t* u8[kNumSlots] = {};
  std::int32_t* i32[kNumSlots] = {};
  std::size_t stride[kNumSlots] = {};

  VertexSink(PointCloud& c, const VertexPlan& plan, std::size_t n) {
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
  void set(int slot, float* p, std::size_t s) {
    f[slot] = p;
    stride[slot] = s;
  }
};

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

// ---- value sources for the generic row walker ----------------------------------------------------------

class BinarySource {
 public:
  BinarySource(std::string_view bytes, std::uint64_t pos, bool swap, const std::string& path)
      : data_(bytes.data()), size_(bytes.size()), pos_(pos), swap_(swap), path_(path) {}

  std::uint64_t pos() const { return pos_; }
  std::uint64_t remaining() const { return size_ - pos_; }
  void advance(std::uint64_t n) { pos_ += n; }  // callers check remaining() first
  bool swap() const { return swap_; }
  const char* here() const { return data_ + pos_; }

  void beginRow(const Ctx&) {}
  void endRow(const Ctx&) {}

  double scalar(PlyType t, const Ctx& c) {
    const std::size_t s = detail::typeSize(t);
    if (remaining() < s)
      fail(path_, "truncated data: " + rowName(c) + " property " + quote(c.prop) + " needs " + num(s) +
                      " bytes, file has " + num(remaining()) + " left");
    const double v = detail::loadAsDouble(t, swap_, data_ + pos_);
    pos_ += s;
    return v;
  }
  std::uint64_t listCount(const Prop& p, const Ctx& c) {
    const double v = scalar(p.count_type, c);
    if (v < 0) fail(path_, rowName(c) + ": list " + quote(c.prop) + " has negative count " + num(v));
    const auto n = static_cast<std::uint64_t>(v);
    if (!productFits(n, detail::typeSize(p.type), remaining()))
      fail(path_, rowName(c) + ": list " + quote(c.prop) + " count " + num(n) + " needs " +
                      productString(n, detail::typeSize(p.type)) + " bytes, file has " + num(remaining()) + " left");
    return n;
  }
  void skipList(const Prop& p, std::uint64_t n, const Ctx&) { pos_ += n * detail::typeSize(p.type); }

 private:
  const char* data_;
  std::uint64_t size_;
  std::uint64_t pos_;
  bool swap_;
  const std::string& path_;
};

class AsciiSource {
 public:
  AsciiSource(std::string_view bytes, std::uint64_t pos, std::uint64_t line, const std::string& path)
      : data_(bytes.data()), size_(bytes.size()), pos_(pos), line_(line), path_(path) {}

  std::uint64_t remaining() const { return size_ - pos_; }

  // Rows are lines; blank lines between rows are skipped.
  void beginRow(const Ctx& c) {
    for (;;) {
      while (pos_ < size_ && isSep(data_[pos_])) ++pos_;
      if (pos_ == size_)
        fail(path_, "truncated data: element " + quote(c.element) + " declares " + num(c.rows) +
                        " rows, the file ends at row " + num(c.row));
      if (data_[pos_] != '\n') return;
      ++pos_;
      ++line_;
    }
  }
  void endRow(const Ctx& c) {
    while (pos_ < size_ && isSep(data_[pos_])) ++pos_;
    if (pos_ < size_ && data_[pos_] != '\n')
      fail(path_, "line " + num(line_) + ": too many values for " + rowName(c) + " (unexpected " +
                      quote(tokenAt(pos_)) + ")");
    if (pos_ < size_) {
      ++pos_;
      ++line_;
    }
  }

  double scalar(PlyType t, const Ctx& c) {
    while (pos_ < size_ && isSep(data_[pos_])) ++pos_;
    if (pos_ == size_ || data_[pos_] == '\n')
      fail(path_, "line " + num(line_) + ": too few values on the line for " + rowName(c) + " (missing property " +
                      quote(c.prop) + ")");
    const char* begin = data_ + pos_;
    const char* end = data_ + size_;
    const char* p = begin;
    if (*p == '+' && p + 1 < end && (std::isdigit(static_cast<unsigned char>(p[1])) || p[1] == '.')) ++p;
    double v = 0;
    std::from_chars_result r{};
    if (detail::isIntegral(t)) {
      long long iv = 0;
      r = std::from_chars(p, end, iv);
      if (r.ec == std::errc() && (iv < detail::typeMin(t) || iv > detail::typeMax(t))) r.ec = std::errc::result_out_of_range;
      v = static_cast<double>(iv);
    } else if (t == PlyType::kFloat32) {
      float fv = 0;
      r = std::from_chars(p, end, fv);
      v = fv;
      if (r.ec == std::errc::result_out_of_range) {
        v = underflowOrFail(p, r.ptr, t, c);
        r.ec = std::errc();
      }
    } else {
      r = std::from_chars(p, end, v);
      if (r.ec == std::errc::result_out_of_range) {
        v = underflowOrFail(p, r.ptr, t, c);
        r.ec = std::errc();
      }
    }
    if (r.ec == std::errc::invalid_argument || (r.ptr < end && !isSep(*r.ptr) && *r.ptr != '\n'))
      fail(path_, "line " + num(line_) + ": " + quote(tokenAt(pos_)) + " is not a valid " + detail::typeName(t) +
                      " (" + rowName(c) + ", property " + quote(c.prop) + ")");
    if (r.ec == std::errc::result_out_of_range) outOfRange(t, c);
    pos_ = static_cast<std::uint64_t>(r.ptr - data_);
    return v;
  }
  std::uint64_t listCount(const Prop& p, const Ctx& c) {
    const double v = scalar(p.count_type, c);
    if (v < 0) fail(path_, "line " + num(line_) + ": " + rowName(c) + " list " + quote(c.prop) + " has negative count " + num(v));
    const auto n = static_cast<std::uint64_t>(v);
    // Each item needs at least one digit and one separator.
    if (!productFits(n, 2, remaining() + 1))
      fail(path_, "line " + num(line_) + ": " + rowName(c) + " list " + quote(c.prop) + " count " + num(n) +
                      " cannot fit in the " + num(remaining()) + " bytes left");
    return n;
  }
  void skipList(const Prop& p, std::uint64_t n, const Ctx& c) {
    for (std::uint64_t k = 0; k < n; ++k) scalar(p.type, c);
  }

 private:
  std::string_view tokenAt(std::uint64_t at) const {
    std::uint64_t e = at;
    while (e < size_ && !isSep(data_[e]) && data_[e] != '\n') ++e;
    return {data_ + at, static_cast<std::size_t>(e - at)};
  }
  [[noreturn]] void outOfRange(PlyType t, const Ctx& c) const {
    fail(path_, "line " + num(line_) + ": value " + quote(tokenAt(pos_)) + " is out of range for " +
                    detail::typeName(t) + " (" + rowName(c) + ", property " + quote(c.prop) + ")");
  }
  // from_chars reports both overflow and underflow as out of range; underflow is a legitimate tiny value.
  double underflowOrFail(const char* b, const char* e, PlyType t, const Ctx& c) const {
    const std::string tok(b, e);
    errno = 0;
    char* endp = nullptr;
    const double d = std::strtod(tok.c_str(), &endp);
    if ((errno == ERANGE && std::fabs(d) == HUGE_VAL) ||
        (t == PlyType::kFloat32 && std::fabs(d) > static_cast<double>(std::numeric_limits<float>::max())))
      outOfRange(t, c);
    return t == PlyType::kFloat32 ? static_cast<double>(static_cast<float>(d)) : d;
  }

  const char* data_;
  std::uint64_t size_;
  std::uint64_t pos_;
  std::uint64_t line_;
  const std::string& path_;

 public:
  std::uint64_t pos() const { return pos_; }
  std::uint64_t line() const { return line_; }
};

// Refuses a row count that cannot fit in the bytes left, before anything is allocated for it.
void checkRowCount(const Elem& e, bool ascii, std::uint64_t remaining, const std::string& path) {
  if (e.props.empty()) return;
  if (ascii) {
    // Every value needs at least one character and one separator (the very last one no separator).
    const std::uint64_t values = e.props.size();
    if (!productFits(e.count, 2 * values, remaining + 1))
      fail(path, "truncated data: element " + quote(e.name) + " declares " + num(e.count) + " rows of at least " +
                     num(values) + " values, the ascii data has only " + num(remaining) + " bytes left");
    return;
  }
  if (e.fixed) {
    if (!productFits(e.count, e.row_size, remaining))
      fail(path, "truncated data: expected " + productString(e.count, e.row_size) + " bytes of " +
                     std::string(e.name) + " data, file has " + num(remaining));
  } else if (!productFits(e.count, e.min_row, remaining)) {
    fail(path, "truncated data: expected at least " + productString(e.count, e.min_row) + " bytes of " +
                   std::string(e.name) + " data, file has " + num(remaining));
  }
}

// ---- element readers ----------------------------------------------------------------------------------

// Fixed-size binary vertex rows: columns decoded with type-specialised loops, in cache-sized blocks.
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
    off += detail::typeSize(e.props[i].type);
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
                       c.slot, detail::loadAsDouble(c.type, swap, rows + bad * stride + c.offset));
    }
  }
  src.advance(static_cast<std::uint64_t>(n) * stride);
}

// Consumes one property of the current row (a scalar or a whole list) without storing it.
template <class Src>
void skipProperty(Src& src, const Prop& p, Ctx& c) {
  if (p.is_list)
    src.skipList(p, src.listCount(p, c), c);
  else
    src.scalar(p.type, c);
}

template <class Src>
void readVerticesGeneric(Src& src, const Elem& e, const VertexPlan& plan, const VertexSink& sink,
                         const std::string& path) {
  Ctx c{e.name, 0, e.count, {}};
  for (std::uint64_t row = 0; row < e.count; ++row) {
    c.row = row;
    c.prop = {};
    src.beginRow(c);
    for (std::size_t i = 0; i < e.props.size(); ++i) {
      const Prop& p = e.props[i];
      c.prop = p.name;
      if (p.is_list) {
        src.skipList(p, src.listCount(p, c), c);
        continue;
      }
      const double v = src.scalar(p.type, c);
      if (plan.slot_of_prop[i] >= 0) storeValue(sink, plan.slot_of_prop[i], row, v, path, p.name);
    }
    src.endRow(c);
  }
}

template <class Src>
void skipElementGeneric(Src& src, const Elem& e) {
  Ctx c{e.name, 0, e.count, {}};
  for (std::uint64_t row = 0; row < e.count; ++row) {
    c.row = row;
    c.prop = {};
    src.beginRow(c);
    for (const Prop& p : e.props) {
      c.prop = p.name;
      skipProperty(src, p, c);
    }
    src.endRow(c);
  }
}

template <class Src>
void readFaces(Src& src, const Elem& e, std::size_t index_prop, std::uint64_t vertex_count,
               std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& path) {
  // A valid face takes at least its count and three indices (binary) or four values (ascii): reserve no
  // more triangles than the bytes left can hold, whatever the declared count.
  const std::uint64_t min_face = std::is_same_v<Src, AsciiSource>
                                     ? 8
                                     : e.min_row + 3 * detail::typeSize(e.props[index_prop].type);
  faces.reserve(static_cast<std::size_t>(std::min(e.count, src.remaining() / min_face)));
  std::vector<std::uint32_t> poly;
  Ctx c{e.name, 0, e.count, {}};
  for (std::uint64_t row = 0; row < e.count; ++row) {
    c.row = row;
    c.prop = {};
    src.beginRow(c);
    for (std::size_t i = 0; i < e.props.size(); ++i) {
      const Prop& p = e.props[i];
      c.prop = p.name;
      if (i != index_prop) {
        skipProperty(src, p, c);
        continue;
      }
      const std::uint64_t n = src.listCount(p, c);
      if (n < 3) fail(path, "face " + num(row) + " has " + num(n) + " vertices, at least 3 needed");
      poly.clear();
      for (std::uint64_t k = 0; k < n; ++k) {
        const double v = src.scalar(p.type, c);
        if (!(v == std::floor(v))) fail(path, "face " + num(row) + ": vertex index " + num(v) + " is not an integer");
        if (v < 0) fail(path, "face " + num(row) + ": negative vertex index " + num(v));
        if (v >= static_cast<double>(vertex_count) || v > 4294967295.0)
          fail(path, "face " + num(row) + ": vertex index " + num(v) + " out of range (the file has " +
                         num(vertex_count) + " vertices)");
        poly.push_back(static_cast<std::uint32_t>(v));
      }
      for (std::size_t k = 1; k + 1 < poly.size(); ++k) faces.push_back({poly[0], poly[k], poly[k + 1]});
    }
    src.endRow(c);
  }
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
  if (params.z_up) {
    const Pose r = zUpToYUp();
    for (auto& p : c.positions) p = r.apply(p);
    for (auto& n : c.normals) n = r.rotate(n);
  }
}

}  // namespace

const char* formatName(PlyFormat f) {
  switch (f) {
    case PlyFormat::kAscii: return "ascii";
    case PlyFormat::kBinaryLittleEndian: return "binary_little_endian";
    case PlyFormat::kBinaryBigEndian: return "binary_big_endian";
  }
  return "?";
}

PlyHeader parsePlyHeader(std::string_view bytes, const std::string& path) {
  if (bytes.empty()) fail(path, "empty file");
  PlyHeader h;
  std::size_t pos = 0;
  std::uint64_t line_no = 0;
  std::string_view line;
  auto next = [&]() -> bool {
    if (pos >= bytes.size()) return false;
    const std::size_t nl = bytes.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? bytes.size() : nl;
    line = bytes.substr(pos, end - pos);
    pos = nl == std::string_view::npos ? bytes.size() : nl + 1;
    ++line_no;
    return true;
  };
  auto trimmed = [](std::string_view s) {
    while (!s.empty() && isSep(s.back())) s.remove_suffix(1);
    while (!s.empty() && isSep(s.front())) s.remove_prefix(1);
    return s;
  };
  if (bytes.size() < 3 || bytes.substr(0, 3) != "ply" || !next() || trimmed(line) != "ply")
    fail(path, "missing 'ply' magic on the first line (not a PLY file)");

  bool have_format = false;
  bool ended = false;
  std::vector<std::string_view> tok;
  auto where = [&] { return "header line " + num(line_no) + ": "; };
  while (next()) {
    splitTokens(line, tok);
    if (tok.empty()) continue;
    const std::string_view kw = tok[0];
    if (kw == "format") {
      if (have_format) fail(path, where() + "duplicate format line");
      if (!h.elements.empty()) fail(path, where() + "format line after an element");
      if (tok.size() != 3) fail(path, where() + "bad format line " + quote(trimmed(line)));
      if (tok[1] == "ascii") h.format = PlyFormat::kAscii;
      else if (tok[1] == "binary_little_endian") h.format = PlyFormat::kBinaryLittleEndian;
      else if (tok[1] == "binary_big_endian") h.format = PlyFormat::kBinaryBigEndian;
      else fail(path, where() + "unknown format " + quote(tok[1]));
      if (tok[2] != "1.0" && tok[2] != "1") fail(path, where() + "unsupported format version " + quote(tok[2]));
      have_format = true;
    } else if (kw == "comment") {
      std::string_view text = line.substr(static_cast<std::size_t>(tok[0].data() + tok[0].size() - line.data()));
      h.comments.emplace_back(trimmed(text));
    } else if (kw == "obj_info") {
      // Free-form metadata; nothing in it affects the data layout.
    } else if (kw == "element") {
      if (!have_format) fail(path, where() + "element before the format line");
      if (tok.size() != 3) fail(path, where() + "bad element line " + quote(trimmed(line)));
      const auto count = parseCount(tok[2]);
      if (!count) fail(path, where() + "bad element count " + quote(tok[2]) + " for element " + quote(tok[1]));
      if (h.find(tok[1])) fail(path, where() + "duplicate element " + quote(tok[1]));
      h.elements.push_back(PlyElement{std::string(tok[1]), *count, {}});
    } else if (kw == "property") {
      if (h.elements.empty()) fail(path, where() + "property before any element");
      PlyElement& el = h.elements.back();
      PlyProperty prop;
      if (tok.size() == 3 && tok[1] != "list") {
        if (!detail::parseType(tok[1])) fail(path, where() + "unknown property type " + quote(tok[1]));
        prop.type = std::string(tok[1]);
        prop.name = std::string(tok[2]);
      } else if (tok.size() == 5 && tok[1] == "list") {
        const auto ct = detail::parseType(tok[2]);
        if (!ct) fail(path, where() + "unknown list count type " + quote(tok[2]));
        if (!detail::isIntegral(*ct)) fail(path, where() + "list count type " + quote(tok[2]) + " is not an integer type");
        if (!detail::parseType(tok[3])) fail(path, where() + "unknown property type " + quote(tok[3]));
        prop.is_list = true;
        prop.count_type = std::string(tok[2]);
        prop.type = std::string(tok[3]);
        prop.name = std::string(tok[4]);
      } else {
        fail(path, where() + "bad property line " + quote(trimmed(line)));
      }
      for (const auto& other : el.properties)
        if (other.name == prop.name)
          fail(path, where() + "duplicate property " + quote(prop.name) + " in element " + quote(el.name));
      el.properties.push_back(std::move(prop));
    } else if (kw == "end_header") {
      if (tok.size() != 1) fail(path, where() + "bad end_header line " + quote(trimmed(line)));
      ended = true;
      break;
    } else {
      fail(path, where() + "unknown header keyword " + quote(kw));
    }
  }
  if (!ended) fail(path, "no end_header line (header incomplete)");
  if (!have_format) fail(path, "no format line in the header");
  h.data_offset = pos;
  return h;
}

PlyData parsePly(std::string_view bytes, const std::string& path, const PlyReadParams& params) {
  if (bytes.size() > params.max_bytes)
    fail(path, "file of " + num(static_cast<std::uint64_t>(bytes.size())) + " bytes exceeds the limit of " +
                   num(params.max_bytes));
  PlyData out;
  out.header = parsePlyHeader(bytes, path);
  const PlyHeader& h = out.header;
  const PlyElement* vertex_el = h.find("vertex");
  if (!vertex_el) fail(path, "no vertex element");
  const Elem vertex = compile(*vertex_el);
  const VertexPlan plan = planVertex(vertex, path, params);

  std::size_t index_prop = 0;
  if (const PlyElement* face_el = h.find("face")) {
    bool found = false;
    for (const char* n : {"vertex_indices", "vertex_index"}) {
      for (std::size_t i = 0; i < face_el->properties.size() && !found; ++i)
        if (face_el->properties[i].name == n) {
          if (!face_el->properties[i].is_list) fail(path, std::string("face property '") + n + "' is not a list");
          index_prop = i;
          found = true;
        }
      if (found) break;
    }
    if (!found) fail(path, "face element has no vertex_indices (or vertex_index) list");
  }

  const bool ascii = h.format == PlyFormat::kAscii;
  const bool swap = (h.format == PlyFormat::kBinaryBigEndian) == detail::hostIsLittleEndian();
  if (ascii) {
    std::uint64_t header_lines = 0;
    for (std::uint64_t i = 0; i < h.data_offset; ++i) header_lines += bytes[i] == '\n';
    AsciiSource src(bytes, h.data_offset, header_lines + 1, path);
    for (const PlyElement& pe : h.elements) {
      const Elem e = compile(pe);
      if (e.props.empty()) continue;  // rows without values take no text
      checkRowCount(e, true, src.remaining(), path);
      if (e.name == "vertex") {
        const VertexSink sink(out.mesh.vertices, plan, static_cast<std::size_t>(e.count));
        readVerticesGeneric(src, e, plan, sink, path);
      } else if (e.name == "face") {
        readFaces(src, e, index_prop, vertex.count, out.mesh.faces, path);
      } else {
        skipElementGeneric(src, e);
      }
    }
    std::uint64_t p = src.pos();
    std::uint64_t line = src.line();
    while (p < bytes.size() && (isSep(bytes[p]) || bytes[p] == '\n')) line += bytes[p++] == '\n';
    if (p < bytes.size()) fail(path, "line " + num(line) + ": unexpected data after the last element");
  } else {
    BinarySource src(bytes, h.data_offset, swap, path);
    for (const PlyElement& pe : h.elements) {
      const Elem e = compile(pe);
      checkRowCount(e, false, src.remaining(), path);
      if (e.name == "vertex") {
        const VertexSink sink(out.mesh.vertices, plan, static_cast<std::size_t>(e.count));
        if (e.fixed)
          readVerticesFixed(src, e, plan, sink, path);
        else
          readVerticesGeneric(src, e, plan, sink, path);
      } else if (e.name == "face") {
        readFaces(src, e, index_prop, vertex.count, out.mesh.faces, path);
      } else if (e.fixed) {
        src.advance(e.count * e.row_size);  // checked by checkRowCount
      } else {
        skipElementGeneric(src, e);
      }
    }
    if (src.remaining() != 0)
      fail(path, num(src.remaining()) + " trailing bytes after the last element (" + formatName(h.format) + ")");
  }
  finishVertices(out.mesh.vertices, plan, params, path);
  return out;
}

PlyData readPly(const std::string& path, const PlyReadParams& params) {
  const fs::MappedFile file(path, params.max_bytes);
  return parsePly(file.view(), path, params);
}

PointCloud readPointCloud(const std::string& path, const PlyReadParams& params) {
  PlyData d = readPly(path, params);
  if (d.has_faces())
    fail(path, "has " + num(static_cast<std::uint64_t>(d.mesh.faces.size())) +
                   " triangles, it is a mesh, not a point cloud (use readPly and points::sampleMesh)");
  return std::move(d.mesh.vertices);
}

}  // namespace rescan::io
