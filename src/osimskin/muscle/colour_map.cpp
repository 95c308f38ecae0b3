// The built-in colour maps (colour.hpp), designed in Oklab/Oklch and tabulated on first use.
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/colour_space.hpp"

namespace osimskin::muscle {

namespace {

using Lab = std::array<double, 3>;

bool in_gamut(const Lab& lab) {
  const Colour c = oklab_to_linear_srgb(lab);
  return std::all_of(c.begin(), c.end(), [](double x) { return x >= 0.0 && x <= 1.0; });
}

// The largest in-gamut Oklch chroma at lightness L and hue h (radians), by bisection.
double max_chroma(double lightness, double hue) {
  double lo = 0.0, hi = 0.5;
  for (int k = 0; k < 40; ++k) {
    const double c = 0.5 * (lo + hi);
    (in_gamut({lightness, c * std::cos(hue), c * std::sin(hue)}) ? lo : hi) = c;
  }
  return lo;
}

// Chroma clipped to a fraction of the gamut's edge, hue and lightness kept: the margin keeps the
// map inside sRGB after tabulation and float rounding, and off the gamut's kinks.
Lab clip_chroma(double lightness, double chroma, double hue, double margin) {
  const double c = std::min(chroma, margin * max_chroma(lightness, hue));
  return {lightness, c * std::cos(hue), c * std::sin(hue)};
}

constexpr double deg = std::numbers::pi / 180.0;

// heat: lightness falls linearly (L 0.82 -> 0.34); hue turns from the skin's warm orange (62
// degrees, near the default skin's 55) to red (24), faster at first; chroma rises from the
// skin's 0.05 to a peak near sRGB red's and falls a little at the dark end, where the gamut
// narrows.
Lab heat(double s) {
  const double lightness = 0.82 + (0.34 - 0.82) * s;
  const double hue = (62.0 + (24.0 - 62.0) * std::pow(s, 0.7)) * deg;
  const double chroma = 0.05 + 0.16 * std::sin(std::numbers::pi * std::min(1.0, 0.85 * s));
  return clip_chroma(lightness, chroma, hue, 0.92);
}

// yellow-blue: a straight line in Oklab from a light yellow to a dark blue through a neutral grey
// near L 0.62: the b axis (yellow-blue), which protanopes and deuteranopes keep, with a small
// negative a that keeps the yellow from turning orange and the blue from turning violet. Both
// ends lie inside the gamut with a margin, so the line is never clipped: a clipped end would
// bend the path and break the equal steps.
Lab yellow_blue(double s) {
  const Lab y0{0.93, -0.012, 0.105}, y1{0.30, -0.02, -0.11};
  const Lab p{y0[0] + (y1[0] - y0[0]) * s, y0[1] + (y1[1] - y0[1]) * s, y0[2] + (y1[2] - y0[2]) * s};
  return clip_chroma(p[0], std::hypot(p[1], p[2]), std::atan2(p[2], p[1]), 0.95);
}

// Tabulates a design path at equal Oklab arc length: a fine polyline of the path, then entries
// at equal distances along it, so equal steps in t are equal perceptual steps.
ColourMap tabulate(std::string name, std::string description, const std::function<Lab(double)>& path) {
  constexpr int fine = 4096;
  std::vector<Lab> pts(fine);
  std::vector<double> dist(fine, 0.0);
  for (int k = 0; k < fine; ++k) {
    pts[static_cast<std::size_t>(k)] = path(static_cast<double>(k) / (fine - 1));
    if (k > 0) {
      const Lab& a = pts[static_cast<std::size_t>(k - 1)];
      const Lab& b = pts[static_cast<std::size_t>(k)];
      dist[static_cast<std::size_t>(k)] =
          dist[static_cast<std::size_t>(k - 1)] + std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    }
  }
  ColourMap map;
  map.name = std::move(name);
  map.description = std::move(description);
  map.srgb.resize(kColourMapSize);
  map.oklab.resize(kColourMapSize);
  std::size_t j = 0;
  for (std::size_t k = 0; k < kColourMapSize; ++k) {
    const double target = dist.back() * static_cast<double>(k) / (kColourMapSize - 1);
    while (j + 2 < dist.size() && dist[j + 1] < target) ++j;
    const double span = dist[j + 1] - dist[j];
    const double w = span > 0 ? std::clamp((target - dist[j]) / span, 0.0, 1.0) : 0.0;
    Lab lab;
    for (std::size_t c = 0; c < 3; ++c) lab[c] = (1 - w) * pts[j][c] + w * pts[j + 1][c];
    const Colour lin = oklab_to_linear_srgb(lab);
    Rgb rgb;
    for (std::size_t c = 0; c < 3; ++c)
      rgb[c] = static_cast<float>(std::clamp(srgb_encode(std::clamp(lin[c], 0.0, 1.0)), 0.0, 1.0));
    map.srgb[k] = rgb;
    // Oklab of the stored (rounded) colour, so the blend starts from what is displayed.
    map.oklab[k] = srgb_to_oklab({rgb[0], rgb[1], rgb[2]});
  }
  return map;
}

const std::vector<ColourMap>& maps() {
  static const std::vector<ColourMap> all = [] {
    std::vector<ColourMap> m;
    m.push_back(tabulate(
        "heat", "light skin-like peach to orange, red and dark red (the paper's red, perceptually uniform)", heat));
    m.push_back(
        tabulate("yellow-blue", "light yellow through grey to dark blue (for colour-blind viewers)", yellow_blue));
    return m;
  }();
  return all;
}

}  // namespace

Rgb ColourMap::operator()(double t) const {
  const double x = std::isnan(t) ? 0.0 : std::clamp(t, 0.0, 1.0) * static_cast<double>(srgb.size() - 1);
  const auto k = std::min(static_cast<std::size_t>(x), srgb.size() - 2);
  const auto w = static_cast<float>(x - static_cast<double>(k));
  Rgb out;
  // This form gives each entry exactly at w = 0 and w = 1.
  for (std::size_t c = 0; c < 3; ++c) out[c] = srgb[k][c] * (1.0f - w) + srgb[k + 1][c] * w;
  return out;
}

const ColourMap& colour_map(std::string_view name) {
  for (const auto& m : maps()) {
    if (m.name == name) return m;
  }
  std::string names;
  for (const auto& m : maps()) names += (names.empty() ? "" : ", ") + m.name;
  throw_input("", "colour map", "unknown colour map '{}' (expected one of: {})", name, names);
}

std::vector<std::string> colour_map_names() {
  std::vector<std::string> out;
  for (const auto& m : maps()) out.push_back(m.name);
  return out;
}

}  // namespace osimskin::muscle
