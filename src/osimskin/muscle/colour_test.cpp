// The colour maps' perceptual properties (lightness, dichromat views, gamut), the two colour
// modes, the legend and the muscle line colours.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/colour_space.hpp"

namespace osimskin::muscle {
namespace {

Colour to_d(const Rgb& c) { return {c[0], c[1], c[2]}; }

// Thresholds, for `steps` = 32 equal steps of t (the legend's resolution): every step must darken
// CIELAB L* by at least kMinLightnessStep and differ by at least kMinDeltaE (CIE76), for normal
// vision and for each simulated dichromacy. A just-noticeable difference is about 1 to 2.3 CIE76
// units; the maps span about 60 L* units, 1.9 per step.
constexpr int kSteps = 32;
constexpr double kMinLightnessStep = 0.5;
constexpr double kMinDeltaE = 1.5;

struct RampCheck {
  double min_lightness_step = std::numeric_limits<double>::infinity();  // of -dL* (darkening)
  double min_delta_e = std::numeric_limits<double>::infinity();
  double max_delta_e = 0.0;
};

// Lightness and step differences along sRGB colours, as seen by normal vision or a dichromat.
RampCheck check(const std::vector<Rgb>& colours, const Dichromacy* kind) {
  RampCheck r;
  Colour prev{};
  for (std::size_t k = 0; k < colours.size(); ++k) {
    const Colour c = kind ? simulate_dichromacy(*kind, to_d(colours[k])) : to_d(colours[k]);
    const Colour lab = srgb_to_cielab(c);
    if (k > 0) {
      r.min_lightness_step = std::min(r.min_lightness_step, prev[0] - lab[0]);
      const double de = delta_e76(prev, lab);
      r.min_delta_e = std::min(r.min_delta_e, de);
      r.max_delta_e = std::max(r.max_delta_e, de);
    }
    prev = lab;
  }
  return r;
}

std::vector<Rgb> sample_map(const ColourMap& map, int steps) {
  std::vector<Rgb> out;
  for (int k = 0; k < steps; ++k) out.push_back(map(static_cast<double>(k) / (steps - 1)));
  return out;
}

const char* name_of(const Dichromacy* kind) {
  if (!kind) return "normal";
  return *kind == Dichromacy::protanopia     ? "protanopia"
         : *kind == Dichromacy::deuteranopia ? "deuteranopia"
                                             : "tritanopia";
}

void expect_perceptual(const std::string& what, const std::vector<Rgb>& colours) {
  const Dichromacy kinds[] = {Dichromacy::protanopia, Dichromacy::deuteranopia, Dichromacy::tritanopia};
  for (const Dichromacy* kind : {static_cast<const Dichromacy*>(nullptr), &kinds[0], &kinds[1], &kinds[2]}) {
    const RampCheck r = check(colours, kind);
    std::cout << what << ", " << name_of(kind) << ": min dL* " << r.min_lightness_step << ", CIE76 step "
              << r.min_delta_e << " .. " << r.max_delta_e << "\n";
    EXPECT_GE(r.min_lightness_step, kMinLightnessStep) << what << ", " << name_of(kind);
    EXPECT_GE(r.min_delta_e, kMinDeltaE) << what << ", " << name_of(kind);
  }
}

TEST(MuscleColour, MapsAreListedAndUnknownNamesRefused) {
  const auto names = colour_map_names();
  ASSERT_GE(names.size(), 2u);
  EXPECT_NE(std::find(names.begin(), names.end(), "heat"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "yellow-blue"), names.end());
  try {
    colour_map("viridis");
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "colour map");
    EXPECT_NE(e.message().find("'viridis'"), std::string::npos) << e.message();
    for (const auto& n : names) EXPECT_NE(e.message().find(n), std::string::npos) << e.message();
  }
}

TEST(MuscleColour, MapsAreStrictlyMonotoneInLightnessAndUniformInOklab) {
  for (const auto& name : colour_map_names()) {
    const ColourMap& map = colour_map(name);
    ASSERT_EQ(map.srgb.size(), kColourMapSize);
    // Every table entry and 4 points between each pair: L* strictly falls (reads in grey).
    const RampCheck fine = check(sample_map(map, 4 * static_cast<int>(kColourMapSize)), nullptr);
    EXPECT_GT(fine.min_lightness_step, 0.0) << name;
    // Equal steps of t are equal Oklab steps (the arc-length parameterisation): within 5 %.
    double lo = 1e9, hi = 0.0;
    for (int k = 1; k < kSteps; ++k) {
      const Colour a = srgb_to_oklab(to_d(map(static_cast<double>(k - 1) / (kSteps - 1))));
      const Colour b = srgb_to_oklab(to_d(map(static_cast<double>(k) / (kSteps - 1))));
      const double d = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    std::cout << name << ": Oklab step " << lo << " .. " << hi << ", L* " << srgb_to_cielab(to_d(map.srgb.front()))[0]
              << " -> " << srgb_to_cielab(to_d(map.srgb.back()))[0] << "\n";
    EXPECT_LE(hi / lo, 1.05) << name;
  }
}

TEST(MuscleColour, MapsStayOrderedForDichromats) {
  for (const auto& name : colour_map_names()) expect_perceptual(name, sample_map(colour_map(name), kSteps));
}

TEST(MuscleColour, MapsAreInsideTheSrgbGamut) {
  // The design clips chroma inside the gamut with a margin, so no entry was clamped: every
  // channel strictly inside (0, 1) (a clamped one would sit on 0 or 1).
  for (const auto& name : colour_map_names()) {
    const ColourMap& map = colour_map(name);
    for (std::size_t k = 0; k < map.srgb.size(); ++k) {
      for (float c : map.srgb[k]) {
        ASSERT_GT(c, 0.0f) << name << " entry " << k;
        ASSERT_LT(c, 1.0f) << name << " entry " << k;
      }
      const Colour lin = oklab_to_linear_srgb(map.oklab[k]);
      for (double c : lin) ASSERT_TRUE(c > -1e-6 && c < 1 + 1e-6) << name << " entry " << k;
    }
  }
}

TEST(MuscleColour, BlendOverTheDefaultSkinKeepsTheMapsProperties) {
  for (const auto& name : colour_map_names()) {
    ColourOptions o;
    o.map = name;
    const Legend l = legend(o, {}, kSteps);
    expect_perceptual(name + " over the skin", l.gradient);
    // Not clamped either.
    for (const Rgb& c : l.gradient) {
      for (float x : c) EXPECT_TRUE(x > 0.0f && x < 1.0f) << name;
    }
  }
}

TEST(MuscleColour, MapModeEndsAtTheSkinAndTheMapsEnd) {
  for (const auto& name : colour_map_names()) {
    ColourOptions o;
    o.map = name;
    const std::vector<float> i{0.0f, 1.0f, 3.0f, -0.5f, std::numeric_limits<float>::quiet_NaN(), 0.5f};
    std::vector<float> rgb(3 * i.size());
    skin_colours(i, o, rgb);
    const Rgb end = colour_map(name).srgb.back();
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(rgb[static_cast<std::size_t>(c)], o.skin[static_cast<std::size_t>(c)]) << name;  // exactly the skin
      EXPECT_EQ(rgb[3 + static_cast<std::size_t>(c)], end[static_cast<std::size_t>(c)])
          << name;  // exactly the map's end
      EXPECT_EQ(rgb[6 + static_cast<std::size_t>(c)], end[static_cast<std::size_t>(c)]) << name;  // beyond 1: clipped
      EXPECT_EQ(rgb[9 + static_cast<std::size_t>(c)], o.skin[static_cast<std::size_t>(c)]) << name;   // negative: skin
      EXPECT_EQ(rgb[12 + static_cast<std::size_t>(c)], o.skin[static_cast<std::size_t>(c)]) << name;  // NaN: skin
    }
    // Half way: darker than the skin, lighter than the end.
    const double l_skin = srgb_to_cielab(to_d(o.skin))[0], l_end = srgb_to_cielab(to_d(end))[0];
    const double l_mid = srgb_to_cielab({rgb[15], rgb[16], rgb[17]})[0];
    EXPECT_LT(l_mid, l_skin - 10) << name;
    EXPECT_GT(l_mid, l_end + 10) << name;
  }
}

TEST(MuscleColour, PaperModeAddsToRedAndClips) {
  ColourOptions o;
  o.mode = ColourMode::paper;
  o.skin = {0.8f, 0.6f, 0.5f};
  const std::vector<float> i{0.0f, 0.1f, 0.5f, 2.0f, -1.0f};
  std::vector<float> rgb(15);
  skin_colours(i, o, rgb);
  const float expected_red[] = {0.8f, 0.9f, 1.0f, 1.0f, 0.8f};
  for (std::size_t v = 0; v < i.size(); ++v) {
    EXPECT_FLOAT_EQ(rgb[3 * v], expected_red[v]) << v;  // within 4 ulp
    EXPECT_EQ(rgb[3 * v + 1], 0.6f) << v;
    EXPECT_EQ(rgb[3 * v + 2], 0.5f) << v;
  }
}

TEST(MuscleColour, BadSkinAndShortOutputAreRefused) {
  ColourOptions o;
  o.skin = {1.2f, 0.5f, 0.5f};
  std::vector<float> rgb(3);
  EXPECT_THROW(skin_colours(std::vector<float>{0.0f}, o, rgb), InputError);
  ColourOptions bad_map;
  bad_map.map = "nope";
  EXPECT_THROW(skin_colours(std::vector<float>{0.0f}, bad_map, rgb), InputError);
  std::vector<float> short_rgb(2);
  EXPECT_THROW(skin_colours(std::vector<float>{0.0f}, ColourOptions{}, short_rgb), std::invalid_argument);
}

TEST(MuscleColour, LegendTicksFollowTheScale) {
  const Legend f = legend({}, {});
  EXPECT_EQ(f.title, "muscle force, N");
  const std::vector<std::pair<float, std::string>> force{
      {0.0f, "0"}, {0.25f, "3 500 N"}, {0.5f, "7 000 N"}, {0.75f, "10 500 N"}, {1.0f, "14 000 N"}};
  EXPECT_EQ(f.ticks, force);
  IntensityOptions ten;
  ten.max_measure = 10000.0;
  EXPECT_EQ(legend({}, ten).ticks[1].second, "2 500 N");
  IntensityOptions act;
  act.scale = IntensityScale::activation;
  const Legend a = legend({}, act);
  EXPECT_EQ(a.title, "activation");
  const std::vector<std::pair<float, std::string>> activation{
      {0.0f, "0"}, {0.25f, "0.25"}, {0.5f, "0.5"}, {0.75f, "0.75"}, {1.0f, "1"}};
  EXPECT_EQ(a.ticks, activation);
  IntensityOptions zero;
  zero.max_measure = 0.0;
  EXPECT_THROW(legend({}, zero), InputError);
}

TEST(MuscleColour, LegendGradientIsExactlyWhatTheSkinShows) {
  for (ColourMode mode : {ColourMode::map, ColourMode::paper}) {
    for (const auto& name : colour_map_names()) {
      ColourOptions o;
      o.mode = mode;
      o.map = name;
      const Legend l = legend(o, {}, 32);
      ASSERT_EQ(l.gradient.size(), 32u);
      std::vector<float> i(32), rgb(96);
      for (std::size_t k = 0; k < 32; ++k) i[k] = static_cast<float>(static_cast<double>(k) / 31.0);
      skin_colours(i, o, rgb);
      for (std::size_t k = 0; k < 32; ++k) {
        for (std::size_t c = 0; c < 3; ++c) ASSERT_EQ(l.gradient[k][c], rgb[3 * k + c]) << name << " stop " << k;
      }
      EXPECT_EQ(l.gradient.front(), o.skin);
    }
  }
}

TEST(MuscleColour, MuscleLinesGoFromBlueToRedAsInOpenSim) {
  EXPECT_EQ(muscle_line_colour(0.0), (Rgb{0.0f, 0.0f, 1.0f}));
  EXPECT_EQ(muscle_line_colour(1.0), (Rgb{1.0f, 0.0f, 0.0f}));
  EXPECT_EQ(muscle_line_colour(0.25), (Rgb{0.25f, 0.0f, 0.75f}));
  EXPECT_EQ(muscle_line_colour(1.5), (Rgb{1.0f, 0.0f, 0.0f}));
  EXPECT_EQ(muscle_line_colour(-0.5), (Rgb{0.0f, 0.0f, 1.0f}));
  EXPECT_EQ(muscle_line_colour(std::nan("")), (Rgb{0.0f, 0.0f, 1.0f}));
}

TEST(MuscleColour, ColourSpacesRoundTrip) {
  // White is Oklab (1, 0, 0) and CIELAB (100, 0, 0); sRGB <-> Oklab round trip within 1e-6.
  const Colour w = srgb_to_oklab({1, 1, 1});
  EXPECT_NEAR(w[0], 1.0, 1e-4);
  EXPECT_NEAR(w[1], 0.0, 1e-4);
  EXPECT_NEAR(w[2], 0.0, 1e-4);
  EXPECT_NEAR(srgb_to_cielab({1, 1, 1})[0], 100.0, 1e-3);
  EXPECT_NEAR(srgb_to_cielab({0.5, 0.5, 0.5})[0], 53.39, 0.01);  // mid grey
  for (const Colour c : {Colour{0.92, 0.75, 0.64}, Colour{0.1, 0.6, 0.3}, Colour{0.9, 0.1, 0.05}}) {
    const Colour lin = oklab_to_linear_srgb(srgb_to_oklab(c));
    for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(srgb_encode(lin[k]), c[k], 1e-6);
  }
  // Dichromats see grey as grey (rows of the Machado matrices sum to 1): within 1e-5.
  for (Dichromacy d : {Dichromacy::protanopia, Dichromacy::deuteranopia, Dichromacy::tritanopia}) {
    const Colour g = simulate_dichromacy(d, {0.5, 0.5, 0.5});
    for (double x : g) EXPECT_NEAR(x, 0.5, 1e-5);
  }
  // ... and a red and a green of similar lightness alike (the confusion the maps must survive):
  // the simulation removes at least half of their difference.
  const Colour red = srgb_to_cielab(simulate_dichromacy(Dichromacy::deuteranopia, {0.8, 0.3, 0.2}));
  const Colour green = srgb_to_cielab(simulate_dichromacy(Dichromacy::deuteranopia, {0.45, 0.55, 0.2}));
  const double normal = delta_e76(srgb_to_cielab({0.8, 0.3, 0.2}), srgb_to_cielab({0.45, 0.55, 0.2}));
  EXPECT_LT(delta_e76(red, green), 0.5 * normal);
}

}  // namespace
}  // namespace osimskin::muscle
