// Text rasterised on the CPU with stb_truetype (libstb holds the implementation).
#include "render/text.h"

#include <stb_truetype.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/log.h"

namespace rescan::render {

struct Font::Impl {
  std::string data;
  stbtt_fontinfo info{};
  int ascent = 0, descent = 0, line_gap = 0;
};

namespace {
// Decodes UTF-8; malformed bytes give U+FFFD. Each step consumes at least one byte (bounded loop).
std::vector<int> codepoints(std::string_view s) {
  std::vector<int> out;
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (n < 0 || i + static_cast<std::size_t>(n) >= s.size()) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    int cp = n == 0 ? c : n == 1 ? (c & 0x1F) : n == 2 ? (c & 0x0F) : (c & 0x07);
    bool ok = true;
    for (int k = 1; k <= n; ++k) {
      const unsigned char d = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      if ((d >> 6) != 2) ok = false;
      cp = (cp << 6) | (d & 0x3F);
    }
    if (!ok) {
      out.push_back(0xFFFD);
      ++i;
      continue;
    }
    out.push_back(cp);
    i += static_cast<std::size_t>(n) + 1;
  }
  return out;
}
}  // namespace

Font::Font(const std::filesystem::path& path) : impl_(std::make_unique<Impl>()) {
  impl_->data = fs::readFile(path, 64ull << 20);
  const auto* bytes = reinterpret_cast<const unsigned char*>(impl_->data.data());
  const int offset = stbtt_GetFontOffsetForIndex(bytes, 0);
  if (offset < 0 || stbtt_InitFont(&impl_->info, bytes, offset) == 0)
    throw IoError(path.string() + ": not a TrueType font stb_truetype can read");
  stbtt_GetFontVMetrics(&impl_->info, &impl_->ascent, &impl_->descent, &impl_->line_gap);
}

Font::~Font() = default;

int Font::textWidth(std::string_view text, float pixel_height) const {
  if (!(pixel_height > 0.f)) return 0;
  const float scale = stbtt_ScaleForPixelHeight(&impl_->info, pixel_height);
  float x = 0.f;
  const std::vector<int> cps = codepoints(text);
  for (std::size_t i = 0; i < cps.size(); ++i) {
    int adv = 0, lsb = 0;
    stbtt_GetCodepointHMetrics(&impl_->info, cps[i], &adv, &lsb);
    x += static_cast<float>(adv) * scale;
    if (i + 1 < cps.size()) x += scale * static_cast<float>(stbtt_GetCodepointKernAdvance(&impl_->info, cps[i], cps[i + 1]));
  }
  return static_cast<int>(std::ceil(x));
}

int Font::draw(Image& image, int x, int y, std::string_view text, float pixel_height, Rgb color) const {
  if (!(pixel_height > 0.f) || pixel_height > 2000.f || image.empty()) return 0;
  const float scale = stbtt_ScaleForPixelHeight(&impl_->info, pixel_height);
  const int baseline = y + static_cast<int>(std::lround(static_cast<float>(impl_->ascent) * scale));
  float pen = static_cast<float>(x);
  const std::vector<int> cps = codepoints(text);
  std::vector<unsigned char> bitmap;
  for (std::size_t i = 0; i < cps.size(); ++i) {
    int adv = 0, lsb = 0, x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    stbtt_GetCodepointHMetrics(&impl_->info, cps[i], &adv, &lsb);
    const float shift = pen - std::floor(pen);
    stbtt_GetCodepointBitmapBoxSubpixel(&impl_->info, cps[i], scale, scale, shift, 0.f, &x0, &y0, &x1, &y1);
    const int gw = x1 - x0, gh = y1 - y0;
    if (gw > 0 && gh > 0) {
      bitmap.assign(static_cast<std::size_t>(gw) * static_cast<std::size_t>(gh), 0);
      stbtt_MakeCodepointBitmapSubpixel(&impl_->info, bitmap.data(), gw, gh, gw, scale, scale, shift, 0.f, cps[i]);
      const int ox = static_cast<int>(std::floor(pen)) + x0, oy = baseline + y0;
      for (int gy = 0; gy < gh; ++gy) {
        const int py = oy + gy;
        if (py < 0 || py >= image.height) continue;
        for (int gx = 0; gx < gw; ++gx) {
          const int px = ox + gx;
          if (px < 0 || px >= image.width) continue;
          const int a = bitmap[static_cast<std::size_t>(gy) * static_cast<std::size_t>(gw) + static_cast<std::size_t>(gx)];
          if (a == 0) continue;
          std::uint8_t* p = &image.rgba[(static_cast<std::size_t>(py) * static_cast<std::size_t>(image.width) + static_cast<std::size_t>(px)) * 4];
          for (int c = 0; c < 3; ++c)
            p[c] = static_cast<std::uint8_t>((p[c] * (255 - a) + color[static_cast<std::size_t>(c)] * a + 127) / 255);
          p[3] = 255;
        }
      }
    }
    pen += static_cast<float>(adv) * scale;
    if (i + 1 < cps.size()) pen += scale * static_cast<float>(stbtt_GetCodepointKernAdvance(&impl_->info, cps[i], cps[i + 1]));
  }
  return static_cast<int>(std::ceil(pen - static_cast<float>(x)));
}

const Font* defaultFont() {
  static std::once_flag once;
  static std::unique_ptr<Font> font;
  std::call_once(once, [] {
    const char* env = std::getenv("RESCAN_FONT");
    const std::filesystem::path path = env != nullptr && *env != '\0' ? std::filesystem::path(env) : std::filesystem::path(kDefaultFontPath);
    try {
      font = std::make_unique<Font>(path);
    } catch (const std::exception& e) {
      log::warn("render: no font (", e.what(), "); pictures are drawn without text (install fonts-dejavu-core)");
    }
  });
  return font.get();
}

int drawText(Image& image, int x, int y, std::string_view text, float pixel_height, Rgb color) {
  const Font* f = defaultFont();
  return f != nullptr ? f->draw(image, x, y, text, pixel_height, color) : 0;
}

int textWidth(std::string_view text, float pixel_height) {
  const Font* f = defaultFont();
  return f != nullptr ? f->textWidth(text, pixel_height) : 0;
}

}  // namespace rescan::render
