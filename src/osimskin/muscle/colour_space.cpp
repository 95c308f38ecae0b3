#include "osimskin/muscle/colour_space.hpp"

#include <algorithm>
#include <cmath>

namespace osimskin::muscle {

double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

double srgb_encode(double c) { return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055; }

Colour linear_srgb_to_oklab(const Colour& c) {
  // Linear sRGB -> cone-like LMS, cube root, -> Lab (Ottosson's published matrices).
  const double l = std::cbrt(0.4122214708 * c[0] + 0.5363325363 * c[1] + 0.0514459929 * c[2]);
  const double m = std::cbrt(0.2119034982 * c[0] + 0.6806995451 * c[1] + 0.1073969566 * c[2]);
  const double s = std::cbrt(0.0883024619 * c[0] + 0.2817188376 * c[1] + 0.6299787005 * c[2]);
  return {0.2104542553 * l + 0.7936177850 * m - 0.0040720468 * s,
          1.9779984951 * l - 2.4285922050 * m + 0.4505937099 * s,
          0.0259040371 * l + 0.7827717662 * m - 0.8086757660 * s};
}

Colour oklab_to_linear_srgb(const Colour& lab) {
  const double l_ = lab[0] + 0.3963377774 * lab[1] + 0.2158037573 * lab[2];
  const double m_ = lab[0] - 0.1055613458 * lab[1] - 0.0638541728 * lab[2];
  const double s_ = lab[0] - 0.0894841775 * lab[1] - 1.2914855480 * lab[2];
  const double l = l_ * l_ * l_, m = m_ * m_ * m_, s = s_ * s_ * s_;
  return {4.0767416621 * l - 3.3077115913 * m + 0.2309699292 * s,
          -1.2684380046 * l + 2.6097574011 * m - 0.3413193965 * s,
          -0.0041960863 * l - 0.7034186147 * m + 1.7076147010 * s};
}

Colour srgb_to_oklab(const Colour& c) {
  return linear_srgb_to_oklab({srgb_decode(c[0]), srgb_decode(c[1]), srgb_decode(c[2])});
}

Colour linear_srgb_to_cielab(const Colour& c) {
  const double x = (0.4124564 * c[0] + 0.3575761 * c[1] + 0.1804375 * c[2]) / 0.95047;
  const double y = 0.2126729 * c[0] + 0.7151522 * c[1] + 0.0721750 * c[2];
  const double z = (0.0193339 * c[0] + 0.1191920 * c[1] + 0.9503041 * c[2]) / 1.08883;
  constexpr double d = 6.0 / 29.0;
  const auto f = [](double t) { return t > d * d * d ? std::cbrt(t) : t / (3 * d * d) + 4.0 / 29.0; };
  const double fx = f(x), fy = f(y), fz = f(z);
  return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
}

Colour srgb_to_cielab(const Colour& c) {
  return linear_srgb_to_cielab({srgb_decode(c[0]), srgb_decode(c[1]), srgb_decode(c[2])});
}

Colour simulate_dichromacy(Dichromacy kind, const Colour& srgb) {
  // Machado et al. 2009, table of simulation matrices, severity 1.0.
  static constexpr double protan[3][3] = {
      {0.152286, 1.052583, -0.204868}, {0.114503, 0.786281, 0.099216}, {-0.003882, -0.048116, 1.051998}};
  static constexpr double deutan[3][3] = {
      {0.367322, 0.860646, -0.227968}, {0.280085, 0.672501, 0.047413}, {-0.011820, 0.042940, 0.968881}};
  static constexpr double tritan[3][3] = {
      {1.255528, -0.076749, -0.178779}, {-0.078411, 0.930809, 0.147602}, {0.004733, 0.691367, 0.303900}};
  const auto& m = kind == Dichromacy::protanopia ? protan : kind == Dichromacy::deuteranopia ? deutan : tritan;
  const Colour lin{srgb_decode(srgb[0]), srgb_decode(srgb[1]), srgb_decode(srgb[2])};
  Colour out;
  for (int i = 0; i < 3; ++i) {
    const double v = m[i][0] * lin[0] + m[i][1] * lin[1] + m[i][2] * lin[2];
    out[static_cast<std::size_t>(i)] = srgb_encode(std::clamp(v, 0.0, 1.0));
  }
  return out;
}

double delta_e76(const Colour& a, const Colour& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

}  // namespace osimskin::muscle
