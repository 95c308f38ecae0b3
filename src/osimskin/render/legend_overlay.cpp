// Colour-bar legend and corner captions drawn in software onto RGBA8 frames; see
// legend_overlay.hpp. All sizes derive from one font size, so the layout scales as a whole.
#include "osimskin/render/legend_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/render/text_raster.hpp"

namespace osimskin::render {

namespace {

constexpr Rgba8 kPanel{0, 0, 0, 150};  // about 60 % black: white text reads over any skin colour
constexpr Rgba8 kText{255, 255, 255, 255};
constexpr Rgba8 kFrame{230, 230, 230, 255};

int font_size(int image_height, float scale) {
  return std::max(12, static_cast<int>(std::lround(20.0 * image_height / 720.0 * scale)));
}

int px(double font, double factor) { return std::max(1, static_cast<int>(std::lround(font * factor))); }

Rect place(int image_width, int image_height, int w, int h, int margin, Corner corner) {
  const bool right = corner == Corner::TopRight || corner == Corner::BottomRight;
  const bool bottom = corner == Corner::BottomLeft || corner == Corner::BottomRight;
  return {right ? image_width - margin - w : margin, bottom ? image_height - margin - h : margin, w, h};
}

// Translucent rectangle with anti-aliased round corners of radius r.
void fill_rounded(Image& image, const Rect& rect, int r, Rgba8 colour) {
  r = std::min({r, rect.w / 2, rect.h / 2});
  const int y_end = std::min(image.height, rect.y + rect.h), x_end = std::min(image.width, rect.x + rect.w);
  for (int y = std::max(0, rect.y); y < y_end; ++y) {
    const int dy = y - rect.y < r ? r - (y - rect.y) : (y >= rect.y + rect.h - r ? y - (rect.y + rect.h - r) + 1 : 0);
    if (dy == 0) {  // straight band: no corner on this row
      fill_rect(image, rect.x, y, rect.x + rect.w, y + 1, colour);
      continue;
    }
    for (int x = std::max(0, rect.x); x < x_end; ++x) {
      const int dx = x - rect.x < r ? r - (x - rect.x) : (x >= rect.x + rect.w - r ? x - (rect.x + rect.w - r) + 1 : 0);
      double coverage = 1.0;
      if (dx > 0) {
        // Distance from the pixel centre to the corner circle's centre.
        const double d = std::hypot(dx - 0.5, dy - 0.5);
        coverage = std::clamp(r - d + 0.5, 0.0, 1.0);
      }
      const int a = static_cast<int>(std::lround(coverage * colour[3]));
      if (a > 0) blend_pixel(image.pixel(x, y), colour, a);
    }
  }
}

std::uint8_t to_byte(float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

Rgba8 gradient_at(const std::vector<std::array<float, 3>>& stops, double t) {
  if (stops.size() == 1) return {to_byte(stops[0][0]), to_byte(stops[0][1]), to_byte(stops[0][2]), 255};
  const double s = std::clamp(t, 0.0, 1.0) * static_cast<double>(stops.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(s), stops.size() - 2);
  const auto f = static_cast<float>(s - static_cast<double>(i));
  Rgba8 out{0, 0, 0, 255};
  for (int c = 0; c < 3; ++c) out[c] = to_byte(stops[i][c] + (stops[i + 1][c] - stops[i][c]) * f);
  return out;
}

// Sizes shared by layout and drawing.
struct Metrics {
  int font, pad, margin, bar_w, bar_h, tick_len, tick_gap, tick_thickness, title_gap, half_label, cap, radius, frame;
  Metrics(int image_height, float scale) : font(font_size(image_height, scale)) {
    const double f = font;
    pad = px(f, 0.6);
    margin = px(f, 0.6);
    bar_w = px(f, 1.1);
    bar_h = px(f, 11.0);
    tick_len = px(f, 0.35);
    tick_gap = px(f, 0.3);
    tick_thickness = px(f, 1.0 / 14.0);
    title_gap = px(f, 0.45);
    half_label = px(f, 0.55);  // a label centred on the end ticks reaches this far past the bar
    cap = px(f, 0.63);         // DejaVu Sans capital height per pixel height
    radius = px(f, 0.45);
    frame = px(f, 1.0 / 16.0);
  }
};

}  // namespace

LegendLayout layout_legend(int image_width, int image_height, const LegendSpec& spec, Corner corner, float scale) {
  if (spec.gradient.empty()) throw std::invalid_argument("legend: the gradient needs at least one colour");
  for (const auto& [position, label] : spec.ticks) {
    if (!(position >= 0.0f && position <= 1.0f)) {
      throw std::invalid_argument(fmt::format("legend: tick '{}' at {} is outside 0..1", label, position));
    }
  }
  Metrics m(image_height, scale);
  const TextRasterizer& text = shared_text_rasterizer(m.font);
  const int title_h = spec.title.empty() ? 0 : text.height() + m.title_gap;
  // A short image gets a shorter bar rather than a panel taller than the picture.
  const int fixed = 2 * m.margin + 2 * m.pad + title_h + 2 * m.half_label;
  m.bar_h = std::max(m.font, std::min(m.bar_h, image_height - fixed));

  int label_w = 0;
  for (const auto& tick : spec.ticks) label_w = std::max(label_w, text.width(tick.second));
  const int content_w =
      std::max(spec.title.empty() ? 0 : text.width(spec.title),
               m.frame + m.bar_w + m.frame + (spec.ticks.empty() ? 0 : m.tick_len + m.tick_gap + label_w));
  const int content_h = title_h + m.half_label + m.bar_h + m.half_label;

  LegendLayout out;
  out.font_px = m.font;
  out.panel = place(image_width, image_height, content_w + 2 * m.pad, content_h + 2 * m.pad, m.margin, corner);
  out.bar = {out.panel.x + m.pad + m.frame, out.panel.y + m.pad + title_h + m.half_label, m.bar_w, m.bar_h};
  return out;
}

LegendLayout draw_legend(Image& image, const LegendSpec& spec, Corner corner, float scale) {
  const LegendLayout layout = layout_legend(image.width, image.height, spec, corner, scale);
  const Metrics m(image.height, scale);
  const TextRasterizer& text = shared_text_rasterizer(layout.font_px);
  const Rect& bar = layout.bar;

  fill_rounded(image, layout.panel, m.radius, kPanel);
  if (!spec.title.empty()) {
    text.draw(image, layout.panel.x + m.pad, layout.panel.y + m.pad + text.ascent(), spec.title, kText);
  }
  // Frame outside the bar, so every bar pixel is the gradient itself.
  fill_rect(image, bar.x - m.frame, bar.y - m.frame, bar.x + bar.w + m.frame, bar.y + bar.h + m.frame, kFrame);
  for (int row = 0; row < bar.h; ++row) {
    const double t = bar.h > 1 ? static_cast<double>(bar.h - 1 - row) / (bar.h - 1) : 0.0;  // 0 at the bottom
    fill_rect(image, bar.x, bar.y + row, bar.x + bar.w, bar.y + row + 1, gradient_at(spec.gradient, t));
  }
  const int tick_x = bar.x + bar.w + m.frame;
  for (const auto& [position, label] : spec.ticks) {
    const int y = bar.y + bar.h - 1 - static_cast<int>(std::lround(position * static_cast<float>(bar.h - 1)));
    const int y0 = y - m.tick_thickness / 2;
    fill_rect(image, tick_x, y0, tick_x + m.tick_len, y0 + m.tick_thickness, kFrame);
    text.draw(image, tick_x + m.tick_len + m.tick_gap, y + (m.cap + 1) / 2, label, kText);
  }
  return layout;
}

Rect draw_label(Image& image, Corner corner, std::string_view label, float scale) {
  const Metrics m(image.height, scale);
  const TextRasterizer& text = shared_text_rasterizer(m.font);
  const int pad = px(m.font, 0.4);
  const Rect panel =
      place(image.width, image.height, text.width(label) + 2 * pad, text.height() + 2 * pad, m.margin, corner);
  fill_rounded(image, panel, m.radius, kPanel);
  text.draw(image, panel.x + pad, panel.y + pad + text.ascent(), label, kText);
  return panel;
}

}  // namespace osimskin::render
