// Muscle intensity (intensity.hpp) as skin colour, the legend that explains it, and muscle lines
// coloured as OpenSim draws them.
//
// Two modes:
//   paper  BASH's (Schleicher et al., GRAPP 2021, section 5.3): the intensity is added to the
//          red channel of the skin colour and clipped, rgb = (min(1, skin_r + i), skin_g, skin_b).
//          With a light skin (red near 1) this saturates at small intensities.
//   map    a perceptual colour map (colour_map_names) blended over the skin in Oklab:
//            c(i) = M(t) + (1 - t) (skin - M(0)),   t = clamp(i, 0, 1),   M, skin in Oklab,
//          an offset that fades out along the map: i = 0 gives exactly the skin colour, i >= 1
//          exactly the map's end colour, and in between the map's own steps (uniform in Oklab)
//          carried from the skin. With a skin at least as light as M(0) (the default skin and
//          every built-in map) the blended ramp keeps the map's monotone lightness.
//
// Built-in maps, all designed here in Oklab (no copied tables), from low to high intensity light
// to dark, so activity darkens a light skin and the ramp reads in grey and for dichromats:
//   heat         warm light peach (close to the skin) -> orange -> red -> dark red: the
//                paper's red, perceptual; Oklab L 0.82 -> 0.34, hue 62 -> 24 degrees
//   yellow-blue  light yellow -> neutral grey -> dark blue, a straight line in Oklab across the
//                blue-yellow axis that protanopes and deuteranopes keep; L 0.93 -> 0.30
// Each is the Oklch path stated in colour_map.cpp, clipped into the sRGB gamut with a margin and
// re-parameterised by Oklab arc length (equal steps in t are equal perceptual steps), tabulated at
// kColourMapSize entries. The tests (colour_test.cpp) check strictly monotone CIELAB L*, adjacent
// step differences and monotone L* under simulated protanopia, deuteranopia and tritanopia
// (Machado et al. 2009), and the gamut.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "osimskin/muscle/intensity.hpp"

namespace osimskin::muscle {

using Rgb = std::array<float, 3>;  // sRGB, gamma-encoded, each in [0, 1]

enum class ColourMode {
  paper,  // intensity added to the red channel of the skin colour, clipped
  map,    // a perceptual colour map blended over the skin (Oklab offset blend, see above)
};

inline constexpr std::size_t kColourMapSize = 256;

struct ColourMap {
  std::string name;
  std::string description;
  std::vector<Rgb> srgb;                     // kColourMapSize entries, entry k at t = k / (kColourMapSize - 1)
  std::vector<std::array<double, 3>> oklab;  // the same entries in Oklab

  // sRGB at t (clamped to [0, 1]), linear between entries.
  Rgb operator()(double t) const;
};

// InputError (where "colour map") naming the unknown map and listing the names.
const ColourMap& colour_map(std::string_view name);
std::vector<std::string> colour_map_names();

struct ColourOptions {
  ColourMode mode = ColourMode::map;
  std::string map = "heat";
  Rgb skin = {0.92f, 0.75f, 0.64f};  // sRGB: a natural light skin tone (Oklab L 0.84, hue 55 degrees)
};

// intensity -> sRGB for one set of options, prepared once (the map mode's blend tabulated at
// kColourMapSize entries of t, linear between them; the paper mode evaluated exactly).
// InputError (where "skin colour") if a skin component is not in [0, 1]; colour_map's for an
// unknown map (map mode only).
struct ColourRamp {
  ColourMode mode = ColourMode::map;
  Rgb skin{};
  std::array<Rgb, kColourMapSize> table{};  // map mode: c(t_k), table[0] = skin, table.back() = the map's end

  Rgb operator()(float intensity) const;
};
ColourRamp colour_ramp(const ColourOptions& options);

// Per-vertex colours. intensity: V (NaN reads as 0); rgb: out, V * 3 (r, g, b per vertex).
// No allocation (the ColourOptions overload prepares its ramp on the stack);
// std::invalid_argument if rgb is too short.
void skin_colours(std::span<const float> intensity, const ColourRamp& ramp, std::span<float> rgb);
void skin_colours(std::span<const float> intensity, const ColourOptions& options, std::span<float> rgb);

// What a renderer draws beside the image. gradient: `stops` colours bottom (intensity 0) to top
// (intensity 1), sampled from the same ramp as skin_colours, so stop k is exactly
// skin_colours(k / (stops - 1)). ticks: (position in [0, 1], label): with the force scale
// position p is p * max_measure newtons ("0", "3 500 N", ..., "14 000 N"), with the activation
// scale the activation p ("0", "0.25", ..., "1").
struct Legend {
  std::string title;  // "muscle force, N" or "activation"
  std::vector<Rgb> gradient;
  std::vector<std::pair<float, std::string>> ticks;
};
Legend legend(const ColourOptions& colours, const IntensityOptions& intensity, std::size_t stops = 32);

// The colour OpenSim 4 gives a muscle's path, Muscle::computePathColor: (a, 0, 1 - a) for the
// activation a clamped to [0, 1], pure blue at rest to pure red at full activation. NaN: blue.
Rgb muscle_line_colour(double activation);

}  // namespace osimskin::muscle
