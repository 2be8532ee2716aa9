#pragma once
// Line plots of metrics by step (the batch report's picture): a grid of panels, one metric each, every
// series a coloured polyline with dots over the step index. CPU only, on Image and the default font
// (text.h); without the font the lines are drawn and the labels left out.
#include <span>
#include <string>
#include <vector>

#include "render/image.h"

namespace rescan::render {

struct PlotSeries {
  std::string name;            // legend entry
  Rgb color{0, 0, 0};
  std::vector<double> values;  // one per x of the panel; NaN = no value (the line breaks there)
};

struct PlotPanel {
  std::string title;
  std::vector<double> x;       // ascending (step indices)
  std::vector<PlotSeries> series;
  double y_min = 0.0, y_max = 1.0;
};

struct PlotParams {
  std::string title;           // above the grid; empty: none
  int panel_width = 320;       // pixels
  int panel_height = 220;
  int columns = 4;             // panels a row (>= 1)
};

// Throws InvalidArgument for no panels, a series whose value count differs from its panel's x, a panel
// with y_max <= y_min, or non-positive sizes.
Image plotPanels(std::span<const PlotPanel> panels, const PlotParams& params = {});

}  // namespace rescan::render
