#pragma once
// Private to engine/io's PLY reader: the value sources the row walkers read from, binary (with or without
// byte swapping) and ascii (one row per line, blank lines skipped), both bounds-checked against the bytes
// left, and the walkers that consume properties and whole elements without storing them.
#include <cerrno>
#include <charconv>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>

#include "engine/io/ply_layout.h"
#include "engine/io/ply_text.h"
#include "engine/io/ply_types.h"

namespace rescan::io::detail {

// Values of binary rows, read from `pos` on, byte-swapped when the file's endianness is not the host's.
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
    const std::size_t s = typeSize(t);
    if (remaining() < s)
      fail(path_, "truncated data: " + rowName(c) + " property " + quote(c.prop) + " needs " + num(s) +
                      " bytes, file has " + num(remaining()) + " left");
    const double v = loadAsDouble(t, swap_, data_ + pos_);
    pos_ += s;
    return v;
  }
  std::uint64_t listCount(const Prop& p, const Ctx& c) {
    const double v = scalar(p.count_type, c);
    if (v < 0) fail(path_, rowName(c) + ": list " + quote(c.prop) + " has negative count " + num(v));
    const auto n = static_cast<std::uint64_t>(v);
    if (!productFits(n, typeSize(p.type), remaining()))
      fail(path_, rowName(c) + ": list " + quote(c.prop) + " count " + num(n) + " needs " +
                      productString(n, typeSize(p.type)) + " bytes, file has " + num(remaining()) + " left");
    return n;
  }
  void skipList(const Prop& p, std::uint64_t n, const Ctx&) { pos_ += n * typeSize(p.type); }

 private:
  const char* data_;
  std::uint64_t size_;
  std::uint64_t pos_;
  bool swap_;
  const std::string& path_;
};

// Values of ascii rows, read from `pos` on (`line`: that position's line number, for messages). Integers
// must fit their PLY type; float values that underflow read as their tiny value, overflow is an error.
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
    if (isIntegral(t)) {
      long long iv = 0;
      r = std::from_chars(p, end, iv);
      if (r.ec == std::errc() && (iv < typeMin(t) || iv > typeMax(t))) r.ec = std::errc::result_out_of_range;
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
      fail(path_, "line " + num(line_) + ": " + quote(tokenAt(pos_)) + " is not a valid " + typeName(t) +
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
                    typeName(t) + " (" + rowName(c) + ", property " + quote(c.prop) + ")");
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

// Consumes one property of the current row (a scalar or a whole list) without storing it.
template <class Src>
void skipProperty(Src& src, const Prop& p, Ctx& c) {
  if (p.is_list)
    src.skipList(p, src.listCount(p, c), c);
  else
    src.scalar(p.type, c);
}

// Walks the rows of `e` in order: each row begins, every property in order is handed to
// visit(row, index, property, ctx) with ctx naming it (visit consumes it), and the row ends.
template <class Src, class Visit>
void forEachRowProperty(Src& src, const Elem& e, Visit&& visit) {
  Ctx c{e.name, 0, e.count, {}};
  for (std::uint64_t row = 0; row < e.count; ++row) {
    c.row = row;
    c.prop = {};
    src.beginRow(c);
    for (std::size_t i = 0; i < e.props.size(); ++i) {
      const Prop& p = e.props[i];
      c.prop = p.name;
      visit(row, i, p, c);
    }
    src.endRow(c);
  }
}

template <class Src>
void skipElementGeneric(Src& src, const Elem& e) {
  forEachRowProperty(src, e, [&](std::uint64_t, std::size_t, const Prop& p, Ctx& c) { skipProperty(src, p, c); });
}

}  // namespace rescan::io::detail
