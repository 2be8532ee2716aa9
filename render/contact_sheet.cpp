// Contact sheet layout: title, column header, one row per step, legends in the footer.
#include "render/contact_sheet.h"

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"
#include "render/png.h"
#include "render/text.h"

namespace rescan::render {

std::pair<int, int> legendSize(std::span<const LegendEntry> entries, float font_height) {
  const int line = static_cast<int>(std::ceil(font_height * 1.3f));
  int w = 0;
  for (const LegendEntry& e : entries) w = std::max(w, line + 6 + textWidth(e.label, font_height));
  return {w, line * static_cast<int>(entries.size())};
}

int drawLegend(Image& image, int x, int y, std::span<const LegendEntry> entries, float font_height, Rgb text_color) {
  const int line = static_cast<int>(std::ceil(font_height * 1.3f));
  const int sw = std::max(4, static_cast<int>(font_height * 0.8f));
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int yy = y + static_cast<int>(i) * line;
    fillRect(image, x, yy + (line - sw) / 2, sw, sw, {60, 60, 60});
    fillRect(image, x + 1, yy + (line - sw) / 2 + 1, sw - 2, sw - 2, entries[i].color);
    drawText(image, x + sw + 6, yy + (line - static_cast<int>(font_height)) / 2, entries[i].label, font_height, text_color);
  }
  return line * static_cast<int>(entries.size());
}

Image composeContactSheet(std::span<const SheetRow> rows, const ContactSheetParams& p) {
  if (rows.empty()) throw InvalidArgument("composeContactSheet: no rows");
  if (p.cell_width <= 0 || p.cell_height <= 0 || p.gap < 0 || p.label_width < 0 || !(p.font_height > 0.f))
    throw InvalidArgument("composeContactSheet: sizes must be positive (cell " + std::to_string(p.cell_width) + "x" +
                          std::to_string(p.cell_height) + ", gap " + std::to_string(p.gap) + ")");
  std::size_t cols = p.column_labels.size();
  for (const SheetRow& r : rows) {
    if (!p.column_labels.empty() && r.cells.size() > p.column_labels.size())
      throw InvalidArgument("composeContactSheet: row '" + r.label + "' has " + std::to_string(r.cells.size()) +
                            " cells but there are " + std::to_string(p.column_labels.size()) + " column labels");
    cols = std::max(cols, r.cells.size());
  }
  cols = std::max<std::size_t>(cols, 1);
  const int fh = static_cast<int>(std::ceil(p.font_height));
  const int line = static_cast<int>(std::ceil(p.font_height * 1.4f));
  const int title_h = p.title.empty() ? 0 : static_cast<int>(std::ceil(p.font_height * 1.3f * 1.5f)) + p.gap;
  const int header_h = p.column_labels.empty() ? 0 : line;
  int legend_h = 0, legend_w = 0;
  const float lf = p.font_height * 0.85f;
  for (const auto& l : p.legends) {
    const auto [w, h] = legendSize(l, lf);
    legend_h = std::max(legend_h, h);
    legend_w += w + 3 * p.gap;
  }
  if (legend_h > 0) legend_h += 2 * p.gap;
  const int width = std::max(p.label_width + static_cast<int>(cols) * (p.cell_width + p.gap) + p.gap, p.label_width + p.gap + legend_w);
  const int height = p.gap + title_h + header_h + static_cast<int>(rows.size()) * (p.cell_height + p.gap) + legend_h;
  Image sheet = makeImage(width, height, p.background);

  int y = p.gap;
  if (!p.title.empty()) {
    drawText(sheet, p.gap, y, p.title, p.font_height * 1.5f, p.text_color);
    y += title_h;
  }
  const int x0 = p.label_width + p.gap;
  for (std::size_t c = 0; c < p.column_labels.size(); ++c) {
    const int cx = x0 + static_cast<int>(c) * (p.cell_width + p.gap);
    const int tw = textWidth(p.column_labels[c], p.font_height);
    drawText(sheet, cx + std::max(0, (p.cell_width - tw) / 2), y, p.column_labels[c], p.font_height, p.text_color);
  }
  y += header_h;
  for (const SheetRow& r : rows) {
    drawText(sheet, p.gap, y + p.cell_height / 2 - fh, r.label, p.font_height, p.text_color);
    if (!r.caption.empty()) drawText(sheet, p.gap, y + p.cell_height / 2 + 2, r.caption, p.font_height * 0.8f, {90, 90, 90});
    for (std::size_t c = 0; c < r.cells.size(); ++c) {
      const int cx = x0 + static_cast<int>(c) * (p.cell_width + p.gap);
      fillRect(sheet, cx - 1, y - 1, p.cell_width + 2, p.cell_height + 2, {200, 200, 200});
      fillRect(sheet, cx, y, p.cell_width, p.cell_height, {255, 255, 255});
      if (r.cells[c].empty()) continue;
      const Image cell = fitted(r.cells[c], p.cell_width, p.cell_height, true);
      blit(sheet, cell, cx + (p.cell_width - cell.width) / 2, y + (p.cell_height - cell.height) / 2);
    }
    y += p.cell_height + p.gap;
  }
  int lx = x0;
  for (const auto& l : p.legends) {
    drawLegend(sheet, lx, y + p.gap, l, lf, p.text_color);
    lx += legendSize(l, lf).first + 3 * p.gap;
  }
  return sheet;
}

void writeContactSheet(std::span<const SheetRow> rows, const std::filesystem::path& path, const ContactSheetParams& params) {
  writePng(composeContactSheet(rows, params), path);
}

}  // namespace rescan::render
