// Tests for the colour-bar legend and corner captions: gradient ends in the right place and
// colour, layout inside the image at small and large sizes and in every corner, scaling.
#include "osimskin/render/legend_overlay.hpp"

#include <gtest/gtest.h>

#include "support/test_data.hpp"

namespace osimskin::render {
namespace {

LegendSpec activation() {
  return {"activation",
          {{0.0f, 0.0f, 1.0f}, {0.0f, 1.0f, 0.0f}, {1.0f, 0.0f, 0.0f}},
          {{0.0f, "0"}, {0.5f, "0.5"}, {1.0f, "1"}}};
}

void expect_rgb(Rgba8 got, std::array<float, 3> want, const std::string& what, float tolerance = 1.0f) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c] * 255.0f, tolerance) << what << " channel " << c;
}

bool inside(const Rect& inner, const Rect& outer) {
  return inner.x >= outer.x && inner.y >= outer.y && inner.x + inner.w <= outer.x + outer.w &&
         inner.y + inner.h <= outer.y + outer.h;
}

TEST(LegendOverlay, BarBottomIsFirstColourAndTopIsLast) {
  const LegendSpec spec = activation();
  for (const auto& [w, h] : {std::pair{640, 360}, std::pair{1280, 720}, std::pair{1920, 1080}}) {
    Image image(w, h, {128, 128, 128, 255});
    const LegendLayout l = draw_legend(image, spec, Corner::TopRight);
    const std::string size = std::to_string(w) + "x" + std::to_string(h);
    ASSERT_GT(l.bar.h, 20) << size;
    for (int x = l.bar.x; x < l.bar.x + l.bar.w; ++x) {
      expect_rgb(image.at(x, l.bar.y + l.bar.h - 1), spec.gradient.front(), size + " bottom");
      expect_rgb(image.at(x, l.bar.y), spec.gradient.back(), size + " top");
    }
    // The middle row is within half a row of t = 0.5, where the gradient moves 2 * 255 per bar height.
    expect_rgb(image.at(l.bar.x + l.bar.w / 2, l.bar.y + (l.bar.h - 1) / 2), spec.gradient[1], size + " middle",
               1.0f + 255.0f / static_cast<float>(l.bar.h - 1));
    // Bar inside the panel inside the image, which is drawn on (darker than the grey) around the bar.
    EXPECT_TRUE(inside(l.bar, l.panel)) << size;
    EXPECT_TRUE(inside(l.panel, Rect{0, 0, w, h})) << size;
    EXPECT_LT(image.at(l.panel.x + l.panel.w / 2, l.panel.y + 2)[0], 128) << size;
    EXPECT_EQ(image.at(0, h - 1), (Rgba8{128, 128, 128, 255})) << size;  // far corner untouched
  }
}

TEST(LegendOverlay, ScalesWithImageHeightAndReadableWhenSmall) {
  const LegendSpec spec = activation();
  const LegendLayout small = layout_legend(640, 360, spec);
  const LegendLayout mid = layout_legend(1280, 720, spec);
  const LegendLayout large = layout_legend(1920, 1080, spec);
  EXPECT_GE(small.font_px, 12);
  EXPECT_EQ(mid.font_px, 20);
  EXPECT_EQ(large.font_px, 30);
  EXPECT_NEAR(static_cast<double>(large.panel.h) / mid.panel.h, 1.5, 0.1);
  EXPECT_EQ(layout_legend(1280, 720, spec, Corner::TopRight, 2.0f).font_px, 40);
}

TEST(LegendOverlay, EveryCornerStaysInsideTheImage) {
  const LegendSpec spec = activation();
  const Rect image{0, 0, 640, 360};
  for (Corner corner : {Corner::TopLeft, Corner::TopRight, Corner::BottomLeft, Corner::BottomRight}) {
    const LegendLayout l = layout_legend(640, 360, spec, corner);
    EXPECT_TRUE(inside(l.panel, image));
  }
  EXPECT_LT(layout_legend(640, 360, spec, Corner::TopLeft).panel.x, 320);
  EXPECT_GT(layout_legend(640, 360, spec, Corner::BottomRight).panel.y, 0);
  // A very short image shortens the bar instead of overflowing.
  const LegendLayout squat = layout_legend(640, 120, spec);
  EXPECT_LE(squat.panel.y + squat.panel.h, 120);
}

TEST(LegendOverlay, TicksAndTitleDrawText) {
  LegendSpec spec = activation();
  Image with(1280, 720, {128, 128, 128, 255});
  const LegendLayout l = draw_legend(with, spec, Corner::TopLeft);
  spec.ticks.clear();
  spec.title.clear();
  Image without(1280, 720, {128, 128, 128, 255});
  draw_legend(without, spec, Corner::TopLeft);
  // White label pixels right of the bar and title pixels above it.
  int label = 0, title = 0;
  for (int y = 0; y < 720; ++y)
    for (int x = 0; x < 1280; ++x)
      if (with.at(x, y)[0] > 200 && with.at(x, y)[1] > 200 && with.at(x, y)[2] > 200) {
        if (x > l.bar.x + l.bar.w + 2) ++label;
        if (y < l.bar.y - 2) ++title;
      }
  EXPECT_GT(label, 20);
  EXPECT_GT(title, 20);
  EXPECT_THROW(draw_legend(with, LegendSpec{"x", {}, {}}), std::invalid_argument);
  EXPECT_THROW(draw_legend(with, LegendSpec{"x", {{1, 1, 1}}, {{1.5f, "too high"}}}), std::invalid_argument);
}

TEST(LegendOverlay, LabelSitsInItsCornerWithTranslucentPanel) {
  Image image(640, 360, {255, 255, 255, 255});
  const Rect r = draw_label(image, Corner::BottomLeft, "t = 1.23 s");
  EXPECT_GT(r.w, r.h);
  EXPECT_LT(r.x, 20);
  EXPECT_GT(r.y + r.h, 340);
  EXPECT_LE(r.y + r.h, 360);
  // Inside the panel but away from the text: white darkened by ~60 % black, not opaque black.
  const Rgba8 panel = image.at(r.x + r.w / 2, r.y + 1);
  EXPECT_GT(panel[0], 60);
  EXPECT_LT(panel[0], 160);
  EXPECT_EQ(image.at(r.x + r.w + 1, r.y), (Rgba8{255, 255, 255, 255}));
  // Rounded: the very corner pixel is lighter than the panel's edge middle.
  EXPECT_GT(image.at(r.x, r.y)[0], panel[0]);
}

TEST(LegendOverlay, WritesAReadablePreview) {
  // Not a check of looks, but leaves files to look at: /tmp/osimskin-tests/legend_preview/.
  const auto dir = test::scratch_dir("legend_preview");
  for (const auto& [w, h] : {std::pair{640, 360}, std::pair{1920, 1080}}) {
    Image image(w, h, {200, 170, 150, 255});
    draw_legend(image, activation(), Corner::TopRight);
    draw_label(image, Corner::BottomLeft, "t = 1.23 s");
    write_png(dir / (std::to_string(w) + "x" + std::to_string(h) + ".png"), image);
  }
}

}  // namespace
}  // namespace osimskin::render
