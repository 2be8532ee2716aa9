// Compiled element layouts of the PLY reader (ply_layout.h).
#include "engine/io/ply_layout.h"

#include "engine/io/ply_text.h"

namespace rescan::io::detail {

Elem compile(const PlyElement& e) {
  Elem out;
  out.name = e.name;
  out.count = e.count;
  for (const auto& p : e.properties) {
    Prop q;
    q.name = p.name;
    q.type = *parseType(p.type);  // validated by the header parser
    q.is_list = p.is_list;
    if (p.is_list) {
      q.count_type = *parseType(p.count_type);
      out.fixed = false;
      out.min_row += typeSize(q.count_type);
    } else {
      out.row_size += typeSize(q.type);
      out.min_row += typeSize(q.type);
    }
    out.props.push_back(q);
  }
  if (!out.fixed) out.row_size = 0;
  return out;
}

std::string rowName(const Ctx& c) {
  if (c.element == "vertex" || c.element == "face") return std::string(c.element) + " " + num(c.row);
  return "element " + quote(c.element) + " row " + num(c.row);
}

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

}  // namespace rescan::io::detail
