// Message pieces of the PLY reader (ply_text.h).
#include "engine/io/ply_text.h"

#include <charconv>
#include <cmath>
#include <limits>

#include "engine/core/error.h"
#include "engine/core/text.h"

namespace rescan::io::detail {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw IoError(path + ": " + what); }

std::string quote(std::string_view s) { return text::quoted(s, 40); }

std::string num(double v) {
  if (v == std::floor(v) && std::fabs(v) < 9007199254740992.0) return std::to_string(static_cast<std::int64_t>(v));
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string num(std::uint64_t v) { return std::to_string(v); }

std::string productString(std::uint64_t a, std::uint64_t b) {
  std::uint64_t p;
  if (__builtin_mul_overflow(a, b, &p)) return "more than " + num(std::numeric_limits<std::uint64_t>::max());
  return num(p);
}

}  // namespace rescan::io::detail
