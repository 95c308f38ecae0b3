// PNG encoding with stb_image_write (into memory, then an atomic file write) and decoding with
// stb_image; see image_writer.hpp.
#include "osimskin/render/image_writer.hpp"

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>

#include <stb_image.h>
#include <stb_image_write.h>

#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/error.hpp"

namespace osimskin::render {

Image::Image(int w, int h, Rgba8 colour) : width(w), height(h) {
  if (w < 0 || h < 0) throw std::invalid_argument(fmt::format("Image: negative size {}x{}", w, h));
  rgba.resize(static_cast<std::size_t>(w) * h * 4);
  fill(colour);
}

void Image::fill(Rgba8 colour) {
  for (std::size_t i = 0; i + 3 < rgba.size(); i += 4) std::copy(colour.begin(), colour.end(), rgba.begin() + i);
}

void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgba8 colour) {
  x0 = std::max(x0, 0), y0 = std::max(y0, 0);
  x1 = std::min(x1, image.width), y1 = std::min(y1, image.height);
  for (int y = y0; y < y1; ++y) {
    std::uint8_t* p = image.pixel(0, y);
    if (colour[3] == 255) {
      for (int x = x0; x < x1; ++x) std::copy(colour.begin(), colour.end(), p + 4 * x);
    } else {
      for (int x = x0; x < x1; ++x) blend_pixel(p + 4 * x, colour, colour[3]);
    }
  }
}

void flip_rows(Image& image) {
  const auto row = static_cast<std::size_t>(image.stride());
  for (int top = 0, bottom = image.height - 1; top < bottom; ++top, --bottom) {
    std::swap_ranges(image.rgba.begin() + top * row, image.rgba.begin() + (top + 1) * row,
                     image.rgba.begin() + bottom * row);
  }
}

void write_png(const std::filesystem::path& path, const Image& image) {
  if (image.empty() || image.rgba.size() != static_cast<std::size_t>(image.width) * image.height * 4) {
    throw std::runtime_error(
        fmt::format("write_png '{}': the image is empty or its pixel buffer has the wrong size", path.string()));
  }
  // Encode first, so a failing encoder never gets as far as creating a file.
  std::vector<unsigned char> png;
  png.reserve(image.rgba.size() / 2);
  const auto append = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<unsigned char>*>(context);
    const auto* bytes = static_cast<const unsigned char*>(data);
    out->insert(out->end(), bytes, bytes + size);
  };
  if (stbi_write_png_to_func(append, &png, image.width, image.height, 4, image.rgba.data(), image.stride()) == 0) {
    throw std::runtime_error(fmt::format("write_png '{}': PNG encoding failed", path.string()));
  }
  write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

Image read_png(const std::filesystem::path& path) {
  int w = 0, h = 0, channels = 0;
  const std::unique_ptr<stbi_uc, decltype(&stbi_image_free)> data(stbi_load(path.c_str(), &w, &h, &channels, 4),
                                                                  &stbi_image_free);
  if (!data) {
    const char* reason = stbi_failure_reason();
    throw_input(path, "", "cannot read the image: {} (expected a PNG file)", reason ? reason : "unknown error");
  }
  Image image;
  image.width = w;
  image.height = h;
  image.rgba.assign(data.get(), data.get() + static_cast<std::size_t>(w) * h * 4);
  return image;
}

}  // namespace osimskin::render
