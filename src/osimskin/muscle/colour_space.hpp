// Colour spaces for the muscle colour maps and their tests (colour.hpp): sRGB (IEC 61966-2-1,
// D65), Oklab (B. Ottosson, "A perceptual color space for image processing", 2020), CIELAB
// (CIE 15:2004, D65 white), and dichromacy simulation after Machado, Oliveira, Fernandes, "A
// physiologically-based model for simulation of color vision deficiency", IEEE TVCG 15(6) 2009
// (severity 1 matrices, applied to linear sRGB).
//
// All colours are std::array<double, 3>; sRGB components are gamma-encoded in [0, 1], linear
// sRGB components linear light, Oklab L in [0, 1] (a, b about +-0.4), CIELAB L* in [0, 100].
#pragma once

#include <array>

namespace osimskin::muscle {

using Colour = std::array<double, 3>;

double srgb_decode(double c);  // gamma-encoded -> linear
double srgb_encode(double c);  // linear -> gamma-encoded (not clamped)

Colour linear_srgb_to_oklab(const Colour& rgb);
Colour oklab_to_linear_srgb(const Colour& lab);  // may leave [0, 1]: out of gamut
Colour srgb_to_oklab(const Colour& srgb);
Colour linear_srgb_to_cielab(const Colour& rgb);
Colour srgb_to_cielab(const Colour& srgb);

enum class Dichromacy { protanopia, deuteranopia, tritanopia };

// What a dichromat sees of an sRGB colour, as sRGB (clamped to [0, 1]).
Colour simulate_dichromacy(Dichromacy kind, const Colour& srgb);

// CIE 1976 colour difference (Euclidean in CIELAB).
double delta_e76(const Colour& lab1, const Colour& lab2);

}  // namespace osimskin::muscle
