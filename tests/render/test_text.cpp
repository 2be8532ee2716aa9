// Text with stb_truetype: draws where asked, widths grow with the text, bad fonts are clear errors.
#include "render/text.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "tests/support/fixtures.h"

namespace rescan::render {
namespace {

std::size_t darkPixels(const Image& im, int x0, int y0, int x1, int y1) {
  std::size_t n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) n += im.at(x, y)[0] < 128;
  return n;
}

TEST(Text, DrawsInsideItsBoxAndMeasures) {
  ASSERT_TRUE(std::filesystem::exists(kDefaultFontPath)) << "fonts-dejavu-core is part of the toolchain";
  const Font font(kDefaultFontPath);
  Image im = makeImage(200, 60);
  const int adv = font.draw(im, 10, 10, "Step 3", 20.f, {0, 0, 0});
  EXPECT_GT(adv, 30);
  EXPECT_EQ(adv, font.textWidth("Step 3", 20.f));
  EXPECT_GT(darkPixels(im, 10, 10, 10 + adv, 32), 40u);
  EXPECT_EQ(darkPixels(im, 0, 0, 200, 8), 0u);        // nothing above the box
  EXPECT_EQ(darkPixels(im, 12 + adv, 0, 200, 60), 0u);  // nothing right of it
  EXPECT_GT(font.textWidth("Step 30", 20.f), font.textWidth("Step 3", 20.f));
  EXPECT_GT(font.textWidth("Step 3", 40.f), font.textWidth("Step 3", 20.f));
  // Clipped at the borders and harmless with odd input (bad UTF-8, zero size).
  font.draw(im, 190, 50, "clipped \xff\xfe text", 30.f, {0, 0, 0});
  font.draw(im, -50, -50, "off", 30.f, {0, 0, 0});
  EXPECT_EQ(font.draw(im, 0, 0, "x", 0.f, {0, 0, 0}), 0);
  // The default font is the same file, loaded once.
  ASSERT_NE(defaultFont(), nullptr);
  EXPECT_EQ(defaultFont(), defaultFont());
  EXPECT_EQ(textWidth("Step 3", 20.f), adv);
}

TEST(Text, SameTextSamePixels) {
  Image a = makeImage(120, 40), b = makeImage(120, 40);
  drawText(a, 3, 3, "mIoU 0.62", 18.f);
  drawText(b, 3, 3, "mIoU 0.62", 18.f);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, makeImage(120, 40));
}

TEST(Text, BadFontFilesAreIoErrors) {
  const auto dir = fixtures::freshDir();
  fs::writeFileAtomic(dir / "bad.ttf", std::string("this is not a font"));
  const std::string msg = fixtures::ioErrorOf([&] { Font f(dir / "bad.ttf"); });
  EXPECT_TRUE(fixtures::contains(msg, "bad.ttf")) << msg;
  fixtures::ioErrorOf([&] { Font f(dir / "missing.ttf"); });
}

}  // namespace
}  // namespace rescan::render
