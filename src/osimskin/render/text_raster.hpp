// Text drawn onto RGBA8 images (captions, legend labels) with stb_truetype and DejaVu Sans.
// Strings are UTF-8 (ASCII is a subset; malformed bytes draw as U+FFFD). Positions are pixels,
// x to the right and y down, row 0 at the top of the Image.
//
// Each string occupies a box: x .. x + width(text) across, y_baseline - ascent() ..
// y_baseline + descent() down. draw() changes no pixel outside that box (glyph ink that would
// stick out, such as accents above capitals, is clipped to it) nor outside the image.
//
// Glyph bitmaps are rasterised once per character and quarter-pixel position, then cached, so
// drawing a caption every frame costs only the blending of its pixels.
#pragma once

#include <filesystem>
#include <memory>
#include <string_view>

#include "osimskin/render/image_writer.hpp"

namespace osimskin::render {

// /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf (Debian package fonts-dejavu-core).
std::filesystem::path default_font_path();

class TextRasterizer {
 public:
  // pixel_height: the font's ascent + descent in pixels (about 1.25 times the height of a
  // capital letter). A missing or unreadable font file throws std::runtime_error naming it.
  explicit TextRasterizer(float pixel_height, const std::filesystem::path& font = default_font_path());
  ~TextRasterizer();
  TextRasterizer(TextRasterizer&&) noexcept;
  TextRasterizer& operator=(TextRasterizer&&) noexcept;

  // Blends `text` in `colour` (its alpha scales the glyph coverage) over the image, the box's
  // left edge at x and the baseline at y_baseline. Safe to call from several threads.
  void draw(Image& image, int x, int y_baseline, std::string_view text, Rgba8 colour) const;

  int width(std::string_view text) const;  // box width in pixels (0 for an empty string)
  int ascent() const;                      // box extent above the baseline, pixels
  int descent() const;                     // box extent below the baseline, pixels (>= 0)
  int height() const { return ascent() + descent(); }
  float pixel_height() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A rasterizer of the default font at `pixel_height`, made once per size and kept for the
// process, so per-frame overlays do not reload the font or re-rasterise glyphs.
const TextRasterizer& shared_text_rasterizer(int pixel_height);

}  // namespace osimskin::render
