#pragma once
// Image: an RGBA8 picture in row-major order, row 0 at the top (as written to PNG). CPU only.
#include <array>
#include <cstdint>
#include <vector>

#include "engine/core/math.h"

namespace rescan::render {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4 bytes, alpha 255 for rendered pixels

  bool empty() const { return width <= 0 || height <= 0; }
  bool operator==(const Image&) const = default;
  // Pixel (x, y) as RGB; (0, 0) is the top-left corner. Throws InvalidArgument outside the image.
  Rgb at(int x, int y) const;
};

// A width x height image filled with `fill` (alpha 255). Throws InvalidArgument unless
// 0 < width, height <= 32768.
Image makeImage(int width, int height, Rgb fill = {255, 255, 255});

// Sets pixels of [x, x + w) x [y, y + h), clipped to the image.
void fillRect(Image& image, int x, int y, int w, int h, Rgb color);

// A line about `width` pixels wide from (x0, y0) to (x1, y1) (squares stamped every half pixel), clipped.
void drawLine(Image& image, double x0, double y0, double x1, double y1, Rgb color, int width = 2);
// The number of pixels of colour `color` (pictures checked by what they show).
std::size_t countPixels(const Image& image, Rgb color);
// Copies `src` with its top-left corner at (x, y) of `dst`, clipped to `dst`.
void blit(Image& dst, const Image& src, int x, int y);

// Box-filtered (area-averaged) resize to width x height (> 0), deterministic: every output pixel is the
// mean of the source pixels it covers, weighted by overlap. Used for supersampling and contact sheets.
Image resized(const Image& src, int width, int height);

// Resized to fit inside max_width x max_height keeping the aspect ratio (never enlarged beyond 1:1
// unless `allow_enlarge`).
Image fitted(const Image& src, int max_width, int max_height, bool allow_enlarge = false);

}  // namespace rescan::render
