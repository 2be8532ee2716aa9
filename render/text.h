#pragma once
// Text on images with stb_truetype, CPU only. The default font is DejaVu Sans
// (/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf, Debian fonts-dejavu-core). Without it, text is not
// drawn and one warning is logged; nothing fails.
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "render/image.h"

namespace rescan::render {

inline constexpr const char* kDefaultFontPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

class Font {
 public:
  // Loads a TrueType file. Throws IoError naming the path when it cannot be read or parsed.
  explicit Font(const std::filesystem::path& path);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  // Width in pixels of `text` (UTF-8; code points the font lacks draw as its missing glyph) at a line
  // height of `pixel_height` pixels (ascent + descent).
  int textWidth(std::string_view text, float pixel_height) const;
  // Draws `text` with its top-left corner at (x, y), alpha-blended in `color`, clipped to the image.
  // Returns the advance width in pixels.
  int draw(Image& image, int x, int y, std::string_view text, float pixel_height, Rgb color) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The process-wide default font loaded once from kDefaultFontPath (or $RESCAN_FONT), or nullptr (with one
// logged warning) when it is missing. Thread-safe.
const Font* defaultFont();

// Convenience wrappers on defaultFont(): no-ops (returning 0) without a font.
int drawText(Image& image, int x, int y, std::string_view text, float pixel_height, Rgb color = {20, 20, 20});
int textWidth(std::string_view text, float pixel_height);

}  // namespace rescan::render
