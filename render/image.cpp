// Image helpers: fill, blit and the box-filter resize used for supersampling and contact sheets.
#include "render/image.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/error.h"

namespace rescan::render {

std::size_t countPixels(const Image& im, Rgb c) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < im.rgba.size(); i += 4) n += im.rgba[i] == c[0] && im.rgba[i + 1] == c[1] && im.rgba[i + 2] == c[2];
  return n;
}

Rgb Image::at(int x, int y) const {
  if (x < 0 || y < 0 || x >= width || y >= height)
    throw InvalidArgument("Image::at: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                          ") outside a " + std::to_string(width) + "x" + std::to_string(height) + " image");
  const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 4;
  return {rgba[i], rgba[i + 1], rgba[i + 2]};
}

Image makeImage(int width, int height, Rgb fill) {
  if (width <= 0 || height <= 0 || width > 32768 || height > 32768)
    throw InvalidArgument("makeImage: size " + std::to_string(width) + "x" + std::to_string(height) +
                          " outside 1..32768");
  Image im;
  im.width = width;
  im.height = height;
  im.rgba.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  for (std::size_t i = 0; i < im.rgba.size(); i += 4) {
    im.rgba[i] = fill[0];
    im.rgba[i + 1] = fill[1];
    im.rgba[i + 2] = fill[2];
    im.rgba[i + 3] = 255;
  }
  return im;
}

void fillRect(Image& image, int x, int y, int w, int h, Rgb color) {
  const int x0 = std::max(0, x), y0 = std::max(0, y);
  const int x1 = std::min(image.width, x + std::max(0, w)), y1 = std::min(image.height, y + std::max(0, h));
  for (int yy = y0; yy < y1; ++yy)
    for (int xx = x0; xx < x1; ++xx) {
      std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(yy) * static_cast<std::size_t>(image.width) + static_cast<std::size_t>(xx)) * 4];
      p[0] = color[0];
      p[1] = color[1];
      p[2] = color[2];
      p[3] = 255;
    }
}

void drawLine(Image& image, double x0, double y0, double x1, double y1, Rgb color, int width) {
  const double len = std::hypot(x1 - x0, y1 - y0);
  const int n = std::max(1, static_cast<int>(std::ceil(2 * len)));
  const int half = width / 2;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    fillRect(image, static_cast<int>(std::lround(x0 + t * (x1 - x0))) - half, static_cast<int>(std::lround(y0 + t * (y1 - y0))) - half,
             width, width, color);
  }
}

void blit(Image& dst, const Image& src, int x, int y) {
  if (src.empty() || dst.empty()) return;
  const int x0 = std::max(0, x), y0 = std::max(0, y);
  const int x1 = std::min(dst.width, x + src.width), y1 = std::min(dst.height, y + src.height);
  if (x0 >= x1) return;
  for (int yy = y0; yy < y1; ++yy) {
    const std::uint8_t* s = &src.rgba[(static_cast<std::size_t>(yy - y) * static_cast<std::size_t>(src.width) + static_cast<std::size_t>(x0 - x)) * 4];
    std::uint8_t* d = &dst.rgba[(static_cast<std::size_t>(yy) * static_cast<std::size_t>(dst.width) + static_cast<std::size_t>(x0)) * 4];
    std::copy(s, s + static_cast<std::size_t>(x1 - x0) * 4, d);
  }
}

namespace {
// Overlap weights of output cells [i*scale, (i+1)*scale) with source cells, per axis.
struct Span1 {
  int first = 0;
  std::vector<double> w;
};
std::vector<Span1> axisWeights(int src, int dst) {
  std::vector<Span1> out(static_cast<std::size_t>(dst));
  const double scale = static_cast<double>(src) / dst;
  for (int i = 0; i < dst; ++i) {
    const double a = i * scale, b = (i + 1) * scale;
    const int first = static_cast<int>(std::floor(a));
    const int last = std::min(src - 1, static_cast<int>(std::ceil(b)) - 1);
    Span1& s = out[static_cast<std::size_t>(i)];
    s.first = first;
    double total = 0.0;
    for (int k = first; k <= last; ++k) {
      const double wk = std::min<double>(b, k + 1) - std::max<double>(a, k);
      s.w.push_back(std::max(0.0, wk));
      total += s.w.back();
    }
    for (double& wk : s.w) wk /= total > 0 ? total : 1.0;
  }
  return out;
}
}  // namespace

Image resized(const Image& src, int width, int height) {
  if (src.empty()) throw InvalidArgument("resized: empty source image");
  if (width == src.width && height == src.height) return src;
  Image out = makeImage(width, height);
  const auto wx = axisWeights(src.width, width), wy = axisWeights(src.height, height);
  std::vector<double> row(static_cast<std::size_t>(src.width) * 4);
  for (int y = 0; y < height; ++y) {
    const Span1& sy = wy[static_cast<std::size_t>(y)];
    std::fill(row.begin(), row.end(), 0.0);
    for (std::size_t k = 0; k < sy.w.size(); ++k) {
      const std::uint8_t* s = &src.rgba[static_cast<std::size_t>(sy.first + static_cast<int>(k)) * static_cast<std::size_t>(src.width) * 4];
      for (std::size_t i = 0; i < row.size(); ++i) row[i] += sy.w[k] * s[i];
    }
    for (int x = 0; x < width; ++x) {
      const Span1& sx = wx[static_cast<std::size_t>(x)];
      double acc[4] = {0, 0, 0, 0};
      for (std::size_t k = 0; k < sx.w.size(); ++k)
        for (int c = 0; c < 4; ++c) acc[c] += sx.w[k] * row[static_cast<std::size_t>(sx.first + static_cast<int>(k)) * 4 + static_cast<std::size_t>(c)];
      std::uint8_t* d = &out.rgba[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 4];
      for (int c = 0; c < 4; ++c) d[c] = static_cast<std::uint8_t>(std::clamp(std::lround(acc[c]), 0L, 255L));
    }
  }
  return out;
}

Image fitted(const Image& src, int max_width, int max_height, bool allow_enlarge) {
  if (src.empty()) throw InvalidArgument("fitted: empty source image");
  if (max_width <= 0 || max_height <= 0)
    throw InvalidArgument("fitted: bad target size " + std::to_string(max_width) + "x" + std::to_string(max_height));
  double s = std::min(static_cast<double>(max_width) / src.width, static_cast<double>(max_height) / src.height);
  if (!allow_enlarge) s = std::min(s, 1.0);
  const int w = std::max(1, static_cast<int>(std::lround(src.width * s)));
  const int h = std::max(1, static_cast<int>(std::lround(src.height * s)));
  return resized(src, w, h);
}

}  // namespace rescan::render
