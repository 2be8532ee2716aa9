#pragma once
// Contact sheets: one row per step, the pictures of that step side by side, labelled, with a
// title and legends. CPU only.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "render/colors.h"
#include "render/image.h"

namespace rescan::render {

struct SheetRow {
  std::string label;          // drawn left of the row, e.g. "step 2"
  std::string caption;        // second line under the label, e.g. "acc 0.93" (may be empty)
  std::vector<Image> cells;   // the row's pictures, in column order (an empty Image leaves a blank cell)
};

struct ContactSheetParams {
  std::string title;                      // top line (e.g. the scene name); empty: no title line
  std::vector<std::string> column_labels; // one per column, drawn above the first row
  std::vector<std::vector<LegendEntry>> legends;  // drawn in the footer, one block each, left to right
  int cell_width = 400;                   // pixels; each picture is fitted into cell_width x cell_height
  int cell_height = 300;                  // pixels
  int gap = 6;                            // pixels between cells
  int label_width = 110;                  // pixels for the row labels on the left
  float font_height = 18.f;               // pixels
  Rgb background{245, 245, 245};
  Rgb text_color{25, 25, 25};
};

// The sheet as one image: title, column labels, rows (each cell box-filtered into its box, centred), and
// the legends. Throws InvalidArgument when `rows` is empty, a size parameter is not positive, or a row has
// more cells than there are column labels (when labels are given).
Image composeContactSheet(std::span<const SheetRow> rows, const ContactSheetParams& params = {});
// composeContactSheet, then writePng (atomic). Throws IoError naming the path.
void writeContactSheet(std::span<const SheetRow> rows, const std::filesystem::path& path,
                       const ContactSheetParams& params = {});

// Draws a legend block (swatch + label per entry, one entry per line) with its top-left at (x, y);
// returns its height in pixels.
int drawLegend(Image& image, int x, int y, std::span<const LegendEntry> entries, float font_height, Rgb text_color);
// The size a legend block needs: {width, height} in pixels.
std::pair<int, int> legendSize(std::span<const LegendEntry> entries, float font_height);

}  // namespace rescan::render
