// Line plots of metrics by step (plot.h).
#include "render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/core/error.h"
#include "render/text.h"

namespace rescan::render {
namespace {

std::string label(double v) {
  char b[32];
  if (std::abs(v - std::round(v)) < 1e-9) std::snprintf(b, sizeof b, "%.0f", v);
  else std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

}  // namespace

Image plotPanels(std::span<const PlotPanel> panels, const PlotParams& p) {
  if (panels.empty()) throw InvalidArgument("plotPanels: no panels");
  if (p.panel_width < 80 || p.panel_height < 80 || p.columns < 1) throw InvalidArgument("plotPanels: panels need 80 x 80 pixels or more and columns >= 1");
  for (const auto& panel : panels) {
    if (!(panel.y_max > panel.y_min)) throw InvalidArgument("plotPanels: panel '" + panel.title + "' needs y_max > y_min");
    for (const auto& s : panel.series)
      if (s.values.size() != panel.x.size())
        throw InvalidArgument("plotPanels: series '" + s.name + "' of panel '" + panel.title + "' has " + std::to_string(s.values.size()) +
                              " values for " + std::to_string(panel.x.size()) + " x");
  }
  const int cols = std::min<int>(p.columns, static_cast<int>(panels.size()));
  const int rows = (static_cast<int>(panels.size()) + cols - 1) / cols;
  const int head = p.title.empty() ? 0 : 34;
  Image im = makeImage(cols * p.panel_width, head + rows * p.panel_height);
  if (head) drawText(im, 10, 8, p.title, 20.f);
  const Rgb axis{90, 90, 90}, grid{225, 225, 225};
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const PlotPanel& panel = panels[i];
    const int ox = static_cast<int>(i % static_cast<std::size_t>(cols)) * p.panel_width;
    const int oy = head + static_cast<int>(i / static_cast<std::size_t>(cols)) * p.panel_height;
    // plot area inside the panel: room for the title, the y labels, the x labels and the legend
    const int left = ox + 44, right = ox + p.panel_width - 12, top = oy + 28, bottom = oy + p.panel_height - 44;
    drawText(im, ox + 8, oy + 6, panel.title, 15.f);
    const double x0 = panel.x.empty() ? 0.0 : panel.x.front(), x1 = panel.x.empty() ? 1.0 : panel.x.back();
    auto px = [&](double x) { return x1 > x0 ? left + (x - x0) / (x1 - x0) * (right - left) : 0.5 * (left + right); };
    auto py = [&](double y) { return bottom - (std::clamp(y, panel.y_min, panel.y_max) - panel.y_min) / (panel.y_max - panel.y_min) * (bottom - top); };
    for (int g = 0; g <= 4; ++g) {
      const double y = panel.y_min + g * (panel.y_max - panel.y_min) / 4;
      fillRect(im, left, static_cast<int>(std::lround(py(y))), right - left, 1, grid);
      drawText(im, ox + 4, static_cast<int>(std::lround(py(y))) - 7, label(y), 12.f, axis);
    }
    fillRect(im, left, top, 1, bottom - top + 1, axis);
    fillRect(im, left, bottom, right - left + 1, 1, axis);
    for (double x : panel.x) {
      fillRect(im, static_cast<int>(std::lround(px(x))), bottom, 1, 4, axis);
      const std::string t = label(x);
      drawText(im, static_cast<int>(std::lround(px(x))) - textWidth(t, 12.f) / 2, bottom + 5, t, 12.f, axis);
    }
    int legend_x = left;
    for (const auto& s : panel.series) {
      for (std::size_t j = 0; j < s.values.size(); ++j) {
        if (std::isnan(s.values[j])) continue;
        const double ax = px(panel.x[j]), ay = py(s.values[j]);
        fillRect(im, static_cast<int>(std::lround(ax)) - 3, static_cast<int>(std::lround(ay)) - 3, 6, 6, s.color);
        if (j + 1 < s.values.size() && !std::isnan(s.values[j + 1])) drawLine(im, ax, ay, px(panel.x[j + 1]), py(s.values[j + 1]), s.color);
      }
      fillRect(im, legend_x, oy + p.panel_height - 18, 12, 4, s.color);
      legend_x += 16 + drawText(im, legend_x + 16, oy + p.panel_height - 24, s.name, 12.f) + 12;
    }
  }
  return im;
}

}  // namespace rescan::render
