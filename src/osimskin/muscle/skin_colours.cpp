// Intensity to skin colour (colour.hpp): the ramp, prepared once per options, and the per-vertex pass.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/colour_space.hpp"

namespace osimskin::muscle {

ColourRamp colour_ramp(const ColourOptions& options) {
  for (float c : options.skin) {
    if (!(c >= 0.0f && c <= 1.0f)) {
      throw_input("", "skin colour", "expected sRGB components in [0, 1], got ({}, {}, {})", options.skin[0],
                  options.skin[1], options.skin[2]);
    }
  }
  ColourRamp ramp;
  ramp.mode = options.mode;
  ramp.skin = options.skin;
  if (options.mode == ColourMode::paper) return ramp;
  const ColourMap& map = colour_map(options.map);
  const Colour skin = srgb_to_oklab({options.skin[0], options.skin[1], options.skin[2]});
  const std::size_t n = kColourMapSize;
  // c(t) = M(t) + (1 - t) (skin - M(0)) in Oklab; the ends stored as given, so that i = 0 is
  // exactly the skin and i >= 1 exactly the map's end, free of conversion round-off.
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(n - 1);
    Colour lab;
    for (std::size_t c = 0; c < 3; ++c) lab[c] = map.oklab[k][c] + (1.0 - t) * (skin[c] - map.oklab[0][c]);
    const Colour lin = oklab_to_linear_srgb(lab);
    for (std::size_t c = 0; c < 3; ++c)
      ramp.table[k][c] = static_cast<float>(std::clamp(srgb_encode(std::clamp(lin[c], 0.0, 1.0)), 0.0, 1.0));
  }
  ramp.table.front() = options.skin;
  ramp.table.back() = map.srgb.back();
  return ramp;
}

Rgb ColourRamp::operator()(float intensity) const {
  const float i = std::isnan(intensity) ? 0.0f : intensity;
  if (mode == ColourMode::paper) return {std::min(1.0f, skin[0] + std::max(0.0f, i)), skin[1], skin[2]};
  const float x = std::clamp(i, 0.0f, 1.0f) * static_cast<float>(kColourMapSize - 1);
  const auto k = std::min(static_cast<std::size_t>(x), kColourMapSize - 2);
  const float w = x - static_cast<float>(k);
  const Rgb& a = table[k];
  const Rgb& b = table[k + 1];
  // Exact at the entries (w = 0 or 1).
  return {a[0] * (1.0f - w) + b[0] * w, a[1] * (1.0f - w) + b[1] * w, a[2] * (1.0f - w) + b[2] * w};
}

void skin_colours(std::span<const float> intensity, const ColourRamp& ramp, std::span<float> rgb) {
  if (rgb.size() < 3 * intensity.size()) {
    throw std::invalid_argument(
        fmt::format("skin_colours: room for {} floats, {} vertices", rgb.size(), intensity.size()));
  }
  float* out = rgb.data();
  for (std::size_t v = 0; v < intensity.size(); ++v, out += 3) {
    const Rgb c = ramp(intensity[v]);
    out[0] = c[0];
    out[1] = c[1];
    out[2] = c[2];
  }
}

void skin_colours(std::span<const float> intensity, const ColourOptions& options, std::span<float> rgb) {
  const ColourRamp ramp = colour_ramp(options);  // on the stack: 3 KiB, no heap
  skin_colours(intensity, ramp, rgb);
}

}  // namespace osimskin::muscle
