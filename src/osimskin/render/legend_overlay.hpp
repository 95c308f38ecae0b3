// Overlays for rendered frames: a colour-bar legend (a vertical gradient with tick labels and a
// title on a translucent rounded panel) and a caption such as "t = 1.23 s", each in a corner.
// Sizes follow the image height: text is 20 px * (rows / 720) * scale (30 px on 1080 rows),
// but never under 12 px so that 640x360 stays readable; everything else scales with the text.
// Everything is clipped to the image.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "osimskin/render/image_writer.hpp"

namespace osimskin::render {

enum class Corner { TopLeft, TopRight, BottomLeft, BottomRight };

struct LegendSpec {
  std::string title;  // above the bar; may be empty
  // Colour stops, sRGB components 0..1 (as displayed, not linear), evenly spaced from the
  // bottom of the bar (front) to the top (back) and interpolated linearly between. At least one.
  std::vector<std::array<float, 3>> gradient;
  // Labelled ticks: position 0 (bottom) .. 1 (top) along the bar, and the label beside it.
  std::vector<std::pair<float, std::string>> ticks;
};

struct Rect {
  int x = 0, y = 0, w = 0, h = 0;  // top-left corner and size, pixels
};

struct LegendLayout {
  Rect panel;       // the translucent panel
  Rect bar;         // the gradient itself: bottom row = gradient.front(), top row = back()
  int font_px = 0;  // text size used (TextRasterizer pixel height)
};

// Where draw_legend would put everything, without drawing. Throws std::invalid_argument for an
// empty gradient or a tick outside 0..1.
LegendLayout layout_legend(int image_width, int image_height, const LegendSpec& spec, Corner corner = Corner::TopRight,
                           float scale = 1.0f);

LegendLayout draw_legend(Image& image, const LegendSpec& spec, Corner corner = Corner::TopRight, float scale = 1.0f);

// A one-line caption on a translucent panel in a corner; returns the panel's rectangle.
Rect draw_label(Image& image, Corner corner, std::string_view text, float scale = 1.0f);

}  // namespace osimskin::render
