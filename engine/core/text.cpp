#include "engine/core/text.h"

namespace rescan::text {
namespace {

void hexByte(std::string& out, unsigned char c) {
  static const char* kHex = "0123456789abcdef";
  out += "\\x";
  out += kHex[c >> 4];
  out += kHex[c & 15];
}

// Length of the well-formed UTF-8 sequence of a printable code point (>= U+00A0) at s[i], or 0.
std::size_t utf8Letter(std::string_view s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char c = b(0);
  std::size_t n = 0;
  char32_t cp = 0;
  if (c >= 0xc2 && c <= 0xdf) n = 2, cp = c & 0x1f;
  else if (c >= 0xe0 && c <= 0xef) n = 3, cp = c & 0x0f;
  else if (c >= 0xf0 && c <= 0xf4) n = 4, cp = c & 0x07;
  else return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(k) & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (b(k) & 0x3f);
  }
  const char32_t min = n == 2 ? 0x80 : n == 3 ? 0x800 : 0x10000;
  if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;  // overlong, too large, surrogate
  if (cp < 0xa0) return 0;                                                     // C1 controls
  return n;
}

}  // namespace

std::string printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      ++i;
    } else if (const std::size_t n = c >= 0x80 ? utf8Letter(s, i) : 0) {
      out.append(s.substr(i, n));
      i += n;
    } else {
      hexByte(out, c);
      ++i;
    }
  }
  return out;
}

std::string quoted(std::string_view s, std::size_t max_bytes) {
  std::size_t cut = s.size();
  if (cut > max_bytes) {
    // Cut on a character boundary: do not split a UTF-8 sequence (its lead byte would become \xNN).
    cut = max_bytes;
    while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xc0) == 0x80) --cut;
  }
  std::string out(1, '\'');
  out.append(printable(s.substr(0, cut)));
  out.push_back('\'');
  if (cut < s.size()) out.append("...");
  return out;
}

}  // namespace rescan::text
