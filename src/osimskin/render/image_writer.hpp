// RGBA8 images for the renderer's output layer, and PNG files of them.
// Image: width x height pixels, 4 bytes each (R, G, B, A; sRGB, straight alpha), rows packed
// without padding, row 0 at the top (the order of image files; OpenGL reads bottom-up, so a
// glReadPixels buffer needs flip_rows first).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace osimskin::render {

using Rgba8 = std::array<std::uint8_t, 4>;

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  // width * height * 4 bytes, row 0 = top

  Image() = default;
  // A width x height image filled with `fill` (opaque black by default). Throws
  // std::invalid_argument for negative sizes.
  Image(int width, int height, Rgba8 fill = {0, 0, 0, 255});

  int stride() const { return width * 4; }
  bool empty() const { return width <= 0 || height <= 0; }
  std::uint8_t* pixel(int x, int y) { return rgba.data() + (static_cast<std::size_t>(y) * width + x) * 4; }
  const std::uint8_t* pixel(int x, int y) const { return rgba.data() + (static_cast<std::size_t>(y) * width + x) * 4; }
  Rgba8 at(int x, int y) const {
    const std::uint8_t* p = pixel(x, y);
    return {p[0], p[1], p[2], p[3]};
  }
  void fill(Rgba8 colour);
};

// Blends the RGB of `colour` over one pixel with opacity alpha/255 (0..255; colour[3] is not
// applied), rounding to nearest, in the stored sRGB values as UI compositing does. The
// pixel's alpha becomes alpha + old * (1 - alpha), so opaque pixels stay opaque.
inline void blend_pixel(std::uint8_t* dst, const Rgba8& colour, int alpha) {
  for (int c = 0; c < 3; ++c) {
    const int t = (colour[c] - dst[c]) * alpha;
    dst[c] = static_cast<std::uint8_t>(dst[c] + (t + (t >= 0 ? 127 : -127)) / 255);
  }
  dst[3] = static_cast<std::uint8_t>(alpha + (dst[3] * (255 - alpha) + 127) / 255);
}

// Blends `colour` (with its alpha) over the rectangle [x0, x1) x [y0, y1), clipped to the image.
void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgba8 colour);

// Reverses the row order in place (bottom-up OpenGL read-back <-> top-down image).
void flip_rows(Image& image);

// Writes `image` as an 8-bit RGBA PNG, all or nothing (a temporary file beside `path`, renamed
// over it at the end). A bad path or unwritable folder throws InputError; an empty image or an
// encoder failure throws std::runtime_error.
void write_png(const std::filesystem::path& path, const Image& image);

// Reads a PNG (any bit depth or colour type stb_image accepts) as RGBA8. A missing or
// undecodable file throws InputError. Meant for tests and reference images.
Image read_png(const std::filesystem::path& path);

}  // namespace osimskin::render
