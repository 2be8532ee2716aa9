// PLY header parsing (parsePlyHeader, ply.h): the magic line, one format line before any element,
// elements with their scalar and list properties (types validated, duplicates refused), comments kept,
// obj_info ignored, end_header. Every failure is an IoError naming the header line. Linear in the header
// size: names are checked for duplicates in hash sets, and the numbers of elements and of properties per
// element are capped (kMaxElements, kMaxProperties) so a header cannot make the layout work blow up.
#include <charconv>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "engine/io/ply.h"
#include "engine/io/ply_text.h"
#include "engine/io/ply_types.h"

namespace rescan::io {
namespace {

using detail::fail;
using detail::isSep;
using detail::num;
using detail::quote;

// Far above any real scan (the reference layout has 12 vertex properties), far below what would make a
// header costly: beyond these the header is refused as malformed.
constexpr std::size_t kMaxElements = 256;
constexpr std::size_t kMaxProperties = 1024;  // per element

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

}  // namespace

const PlyElement* PlyHeader::find(std::string_view element) const {
  for (const auto& e : elements)
    if (e.name == element) return &e;
  return nullptr;
}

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
  // Names seen so far (views into `bytes`): the elements, and the properties of the current element.
  std::unordered_set<std::string_view> element_names, property_names;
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
      if (!element_names.insert(tok[1]).second) fail(path, where() + "duplicate element " + quote(tok[1]));
      if (h.elements.size() >= kMaxElements)
        fail(path, where() + "more than " + num(std::uint64_t{kMaxElements}) + " elements (not a scan)");
      property_names.clear();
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
      if (!property_names.insert(tok.back()).second)
        fail(path, where() + "duplicate property " + quote(prop.name) + " in element " + quote(el.name));
      if (el.properties.size() >= kMaxProperties)
        fail(path, where() + "element " + quote(el.name) + " has more than " + num(std::uint64_t{kMaxProperties}) +
                       " properties (not a scan)");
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

}  // namespace rescan::io
