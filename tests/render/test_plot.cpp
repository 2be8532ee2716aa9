// Line plots of metrics by step (render/plot.h): layout, the series drawn in their colours, bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/error.h"
#include "render/plot.h"

namespace rescan::render {
namespace {

TEST(Plot, PanelsInAGridWithTheSeriesColours) {
  PlotPanel a{"IT", {1, 2, 3}, {{"engine", {200, 0, 0}, {1.0, 0.5, std::nan("")}}, {"baseline", {0, 0, 200}, {0.2, 0.2, 0.2}}}, 0.0, 1.0};
  PlotPanel b = a;
  b.title = "moved IT";
  PlotParams p;
  p.columns = 1;
  p.panel_width = 200;
  p.panel_height = 150;
  const std::vector<PlotPanel> panels{a, b};
  const Image im = plotPanels(panels, p);
  EXPECT_EQ(im.width, 200);
  EXPECT_EQ(im.height, 2 * 150);  // no title row
  EXPECT_GT(countPixels(im, {200, 0, 0}), 100u);
  EXPECT_GT(countPixels(im, {0, 0, 200}), 100u);
  // the same input gives the same picture
  EXPECT_EQ(plotPanels(panels, p), im);
}

TEST(Plot, BadInputIsRefused) {
  EXPECT_THROW(plotPanels(std::vector<PlotPanel>{}), InvalidArgument);
  PlotPanel a{"IT", {1, 2}, {{"engine", {200, 0, 0}, {1.0}}}, 0.0, 1.0};
  EXPECT_THROW(plotPanels(std::vector<PlotPanel>{a}), InvalidArgument);
  a.series[0].values = {1.0, 0.5};
  a.y_max = 0.0;
  EXPECT_THROW(plotPanels(std::vector<PlotPanel>{a}), InvalidArgument);
}

}  // namespace
}  // namespace rescan::render
