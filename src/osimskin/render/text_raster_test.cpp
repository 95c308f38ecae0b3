// Tests for text drawing: ink stays inside the documented box, widths add up, colours and
// clipping, UTF-8, and the missing-font message.
#include "osimskin/render/text_raster.hpp"

#include <gtest/gtest.h>
#include <stb/stb_truetype.h>

#include <fstream>
#include <iterator>
#include <vector>

#include "osimskin/render/image_writer.hpp"

namespace osimskin::render {
namespace {

struct Changed {
  int count = 0;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;  // bounding box of changed pixels, inclusive
};

Changed diff(const Image& a, const Image& b) {
  Changed c;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      if (a.at(x, y) != b.at(x, y)) {
        ++c.count;
        c.x0 = std::min(c.x0, x), c.y0 = std::min(c.y0, y), c.x1 = std::max(c.x1, x), c.y1 = std::max(c.y1, y);
      }
  return c;
}

TEST(TextRaster, DrawingChangesPixelsOnlyInsideItsBox) {
  const TextRasterizer text(24);
  EXPECT_GT(text.ascent(), 12);
  EXPECT_GT(text.descent(), 2);
  for (const char* s : {"t = 1.00 s", "Jy_gqÅ", "|/\\|", "µ° ±2"}) {
    const Image before(200, 60, {40, 80, 120, 255});
    Image after = before;
    const int x = 30, baseline = 35;
    text.draw(after, x, baseline, s, {255, 255, 0, 255});
    const Changed c = diff(before, after);
    const int w = text.width(s);
    ASSERT_GT(c.count, 0) << s;
    EXPECT_GE(c.x0, x) << s;
    EXPECT_LT(c.x1, x + w) << s;
    EXPECT_GE(c.y0, baseline - text.ascent()) << s;
    EXPECT_LT(c.y1, baseline + text.descent()) << s;
    // And the box is not much larger than the ink: at most 2 px of slack left and right.
    EXPECT_LE(c.x0, x + 2) << s;
    EXPECT_GE(c.x1, x + w - 3) << s;
  }
}

// Total coverage of each glyph rasterised on its own, unclipped, straight from stb_truetype.
double reference_ink(std::u32string_view text, float pixel_height) {
  std::ifstream in(default_font_path(), std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  stbtt_fontinfo font;
  EXPECT_TRUE(stbtt_InitFont(&font, bytes.data(), 0));
  const float scale = stbtt_ScaleForPixelHeight(&font, pixel_height);
  double sum = 0;
  for (const char32_t cp : text) {
    int w = 0, h = 0;
    unsigned char* bitmap =
        stbtt_GetCodepointBitmap(&font, scale, scale, static_cast<int>(cp), &w, &h, nullptr, nullptr);
    for (int i = 0; i < w * h; ++i) sum += bitmap[i];
    stbtt_FreeBitmap(bitmap, nullptr);
  }
  return sum;
}

// The box is large enough that clipping to it removes no ink: descenders, negative left
// bearings (j) and accented capitals come out whole.
TEST(TextRaster, BoxClipsNoInk) {
  // j, J and _ reach left of the pen (negative left bearing), _ also right of its advance.
  const std::vector<std::pair<std::string, std::u32string>> cases{{"j", U"j"},
                                                                  {"J", U"J"},
                                                                  {"_", U"_"},
                                                                  {"jJy_gq_", U"jJy_gq_"},
                                                                  {"t = 1.00 s", U"t = 1.00 s"},
                                                                  {"\xc3\x85\xc3\x89", U"\u00c5\u00c9"},
                                                                  {"(|)", U"(|)"}};
  for (const float size : {24.0f, 48.0f}) {
    const TextRasterizer text(size);
    for (const auto& [utf8, codepoints] : cases) {
      Image image(400, 120, {0, 0, 0, 255});
      text.draw(image, 40, 80, utf8, {255, 255, 255, 255});
      double ink = 0;
      for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) ink += image.at(x, y)[0];
      EXPECT_NEAR(ink / reference_ink(codepoints, size), 1.0, 0.01) << utf8 << " at " << size;
    }
  }
}

TEST(TextRaster, WidthsAddUpAndGrow) {
  const TextRasterizer text(20);
  EXPECT_EQ(text.width(""), 0);
  EXPECT_GT(text.width("t = 1.00 s"), text.width("t = 1.0 s"));
  EXPECT_NEAR(text.width("abc") + text.width("def"), text.width("abcdef"), 2);
  // Twice the size, about twice the width.
  const TextRasterizer big(40);
  EXPECT_NEAR(big.width("t = 1.00 s"), 2 * text.width("t = 1.00 s"), 3);
  EXPECT_NEAR(big.height(), 40, 2);
}

TEST(TextRaster, SolidStrokesGetTheExactColourAndAlphaBlends) {
  const TextRasterizer text(48);
  Image image(100, 60, {0, 0, 0, 255});
  text.draw(image, 10, 45, "l", {10, 200, 30, 255});
  int exact = 0;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 100; ++x) exact += image.at(x, y) == Rgba8{10, 200, 30, 255};
  EXPECT_GT(exact, 50);  // the inside of the stem
  Image half(100, 60, {0, 0, 0, 255});
  text.draw(half, 10, 45, "l", {200, 200, 200, 128});
  int brightest = 0;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 100; ++x) brightest = std::max<int>(brightest, half.at(x, y)[0]);
  EXPECT_NEAR(brightest, 100, 1);
  EXPECT_EQ(half.at(15, 30)[3], 255);  // opaque stays opaque
  Image none(100, 60, {0, 0, 0, 255});
  text.draw(none, 10, 45, "l", {255, 255, 255, 0});
  EXPECT_EQ(diff(none, Image(100, 60, {0, 0, 0, 255})).count, 0);
}

TEST(TextRaster, ClipsAtTheImageEdges) {
  const TextRasterizer text(30);
  Image image(40, 20, {0, 0, 0, 255});
  text.draw(image, -15, 10, "Wide text here", {255, 255, 255, 255});
  text.draw(image, 30, 40, "Below", {255, 255, 255, 255});
  text.draw(image, -1000, -1000, "Far away", {255, 255, 255, 255});
  EXPECT_EQ(image.rgba.size(), 40u * 20u * 4u);
  Image empty;
  text.draw(empty, 0, 0, "x", {255, 255, 255, 255});
}

TEST(TextRaster, MalformedUtf8DrawsReplacementWithoutCrashing) {
  const TextRasterizer text(20);
  const std::string bad = "a\xff\xc3(b\xe2\x82";
  EXPECT_GT(text.width(bad), text.width("ab"));
  Image image(100, 30);
  text.draw(image, 2, 20, bad, {255, 255, 255, 255});
}

TEST(TextRaster, MissingFontNamesTheFileAndPackage) {
  try {
    TextRasterizer text(20, "/no/such/font.ttf");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/no/such/font.ttf"), std::string::npos) << what;
    EXPECT_NE(what.find("fonts-dejavu-core"), std::string::npos) << what;
  }
}

TEST(TextRaster, SharedRasterizerIsReusedPerSize) {
  EXPECT_EQ(&shared_text_rasterizer(17), &shared_text_rasterizer(17));
  EXPECT_NE(&shared_text_rasterizer(17), &shared_text_rasterizer(18));
  EXPECT_FLOAT_EQ(shared_text_rasterizer(17).pixel_height(), 17.0f);
}

}  // namespace
}  // namespace osimskin::render
