// Contact sheet layout: rows and columns where documented, labels drawn, legends, errors.
#include "render/contact_sheet.h"

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "render/png.h"
#include "tests/support/fixtures.h"

namespace rescan::render {
namespace {

TEST(ContactSheet, CellsLandInTheirBoxes) {
  ContactSheetParams p;
  p.cell_width = 40;
  p.cell_height = 30;
  p.gap = 4;
  p.label_width = 50;
  p.font_height = 12.f;
  p.column_labels = {"input", "predicted", "truth"};
  std::vector<SheetRow> rows(2);
  rows[0] = {"step 0", "", {makeImage(80, 60, {255, 0, 0}), makeImage(80, 60, {0, 255, 0}), makeImage(80, 60, {0, 0, 255})}};
  rows[1] = {"step 1", "acc 0.9", {makeImage(80, 60, {10, 10, 10}), Image{}, makeImage(80, 60, {0, 0, 255})}};
  const Image s = composeContactSheet(rows, p);
  const int header = static_cast<int>(std::ceil(12.f * 1.4f));
  EXPECT_EQ(s.width, 50 + 3 * (40 + 4) + 4);
  EXPECT_EQ(s.height, 4 + header + 2 * (30 + 4));
  auto cellCentre = [&](int row, int col) {
    return s.at(50 + 4 + col * 44 + 20, 4 + header + row * 34 + 15);
  };
  EXPECT_EQ(cellCentre(0, 0), (Rgb{255, 0, 0}));
  EXPECT_EQ(cellCentre(0, 1), (Rgb{0, 255, 0}));
  EXPECT_EQ(cellCentre(0, 2), (Rgb{0, 0, 255}));
  EXPECT_EQ(cellCentre(1, 0), (Rgb{10, 10, 10}));
  EXPECT_EQ(cellCentre(1, 1), (Rgb{255, 255, 255}));  // blank cell
  // Labels were drawn: dark pixels in the label column of row 0.
  std::size_t dark = 0;
  for (int y = 4 + header; y < 4 + header + 30; ++y)
    for (int x = 0; x < 50; ++x) dark += s.at(x, y)[0] < 100;
  EXPECT_GT(dark, 10u);

  p.legends = {errorLegend()};
  p.title = "scene";
  const Image with = composeContactSheet(rows, p);
  EXPECT_GT(with.height, s.height);
  const auto dir = fixtures::freshDir();
  writeContactSheet(rows, dir / "sheet.png", p);
  EXPECT_EQ(readPng(dir / "sheet.png"), with);
}

TEST(ContactSheet, BadInputThrows) {
  EXPECT_THROW(composeContactSheet(std::vector<SheetRow>{}), InvalidArgument);
  ContactSheetParams p;
  p.column_labels = {"one"};
  std::vector<SheetRow> rows = {{"r", "", {makeImage(4, 4), makeImage(4, 4)}}};
  EXPECT_THROW(composeContactSheet(rows, p), InvalidArgument);
  p.column_labels.clear();
  p.cell_width = 0;
  EXPECT_THROW(composeContactSheet(rows, p), InvalidArgument);
}

TEST(ContactSheet, LegendSwatchesCarryTheirColours) {
  Image im = makeImage(200, 100);
  const auto legend = changesLegend();
  const int h = drawLegend(im, 5, 5, legend, 14.f, {0, 0, 0});
  EXPECT_EQ(h, legendSize(legend, 14.f).second);
  const int line = static_cast<int>(std::ceil(14.f * 1.3f));
  for (std::size_t i = 0; i < legend.size(); ++i)
    EXPECT_EQ(im.at(5 + 5, 5 + static_cast<int>(i) * line + line / 2), legend[i].color) << i;
}

}  // namespace
}  // namespace rescan::render
