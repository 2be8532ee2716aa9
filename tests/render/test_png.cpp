// PNG: deterministic bytes, atomic writes, exact round trip, clear errors.
#include "render/png.h"

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "tests/support/fixtures.h"

namespace rescan::render {
namespace {

Image gradient(int w, int h) {
  Image im = makeImage(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &im.rgba[static_cast<std::size_t>(y * w + x) * 4];
      p[0] = static_cast<std::uint8_t>(x * 7);
      p[1] = static_cast<std::uint8_t>(y * 13);
      p[2] = static_cast<std::uint8_t>((x * y) & 0xFF);
    }
  return im;
}

TEST(Png, RoundTripIsExactAndBytesAreStable) {
  const Image im = gradient(37, 23);
  const std::string a = encodePng(im), b = encodePng(im);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a.substr(1, 3), "PNG");
  EXPECT_EQ(decodePng(a), im);
  const auto dir = fixtures::freshDir();
  writePng(im, dir / "sub" / "g.png");  // parent created
  EXPECT_EQ(readPng(dir / "sub" / "g.png"), im);
  EXPECT_EQ(fs::readFile(dir / "sub" / "g.png"), a);
  // Only the target is left (no temporaries).
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "sub")) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

TEST(Png, ErrorsNameTheProblem) {
  EXPECT_THROW(encodePng(Image{}), InvalidArgument);
  Image bad = makeImage(4, 4);
  bad.rgba.pop_back();
  EXPECT_THROW(encodePng(bad), InvalidArgument);
  const std::string msg = fixtures::ioErrorOf([] { decodePng("not a png at all", "x.png"); });
  EXPECT_TRUE(fixtures::startsWith(msg, "x.png")) << msg;
  const auto dir = fixtures::freshDir();
  fixtures::ioErrorOf([&] { readPng(dir / "missing.png"); });
}

TEST(Image, ResizeAveragesBoxes) {
  Image im = makeImage(4, 2, {0, 0, 0});
  fillRect(im, 0, 0, 2, 2, {200, 100, 0});  // left half
  const Image half = resized(im, 2, 1);
  EXPECT_EQ(half.at(0, 0), (Rgb{200, 100, 0}));
  EXPECT_EQ(half.at(1, 0), (Rgb{0, 0, 0}));
  const Image one = resized(im, 1, 1);
  EXPECT_EQ(one.at(0, 0), (Rgb{100, 50, 0}));
  const Image fit = fitted(makeImage(400, 100), 100, 100);
  EXPECT_EQ(fit.width, 100);
  EXPECT_EQ(fit.height, 25);
  Image dst = makeImage(5, 5, {0, 0, 0});
  blit(dst, makeImage(3, 3, {9, 9, 9}), 3, 3);  // clipped
  EXPECT_EQ(dst.at(4, 4), (Rgb{9, 9, 9}));
  EXPECT_EQ(dst.at(2, 2), (Rgb{0, 0, 0}));
  EXPECT_THROW(makeImage(0, 5), InvalidArgument);
  EXPECT_THROW(dst.at(5, 0), InvalidArgument);
}

}  // namespace
}  // namespace rescan::render
