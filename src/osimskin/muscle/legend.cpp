// The legend beside the rendered skin (colour.hpp).
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/colour.hpp"

namespace osimskin::muscle {

namespace {

// "14 000 N": whole newtons with a space between thousands (SI style), small forces with three
// significant digits.
std::string newtons(double f) {
  if (f == 0.0) return "0";
  if (std::abs(f) < 100.0) return fmt::format("{:.3g} N", f);
  std::string digits = fmt::format("{}", static_cast<long long>(std::llround(std::abs(f))));
  std::string out;
  for (std::size_t k = 0; k < digits.size(); ++k) {
    if (k > 0 && (digits.size() - k) % 3 == 0) out += ' ';
    out += digits[k];
  }
  return (f < 0 ? "-" : "") + out + " N";
}

}  // namespace

Legend legend(const ColourOptions& colours, const IntensityOptions& intensity, std::size_t stops) {
  if (stops < 2) throw std::invalid_argument("legend: at least two gradient stops");
  const bool force = intensity.scale == IntensityScale::force;
  if (force && !(intensity.max_measure > 0.0 && std::isfinite(intensity.max_measure))) {
    throw_input("", "max_measure", "expected C_maxMeasure as a positive force in N, got {}", intensity.max_measure);
  }
  Legend out;
  out.title = force ? "muscle force, N" : "activation";
  // The same ramp and the same float intensities skin_colours gets: the stops match it exactly.
  const ColourRamp ramp = colour_ramp(colours);
  out.gradient.reserve(stops);
  for (std::size_t k = 0; k < stops; ++k) {
    const float t = k + 1 == stops ? 1.0f : static_cast<float>(static_cast<double>(k) / static_cast<double>(stops - 1));
    out.gradient.push_back(ramp(t));
  }
  // Quarters of the scale: 0, C/4, C/2, 3C/4, C (3 500 N steps for the paper's 14 000 N).
  for (int k = 0; k <= 4; ++k) {
    const double p = k / 4.0;
    out.ticks.emplace_back(static_cast<float>(p), force ? newtons(p * intensity.max_measure) : fmt::format("{:g}", p));
  }
  return out;
}

}  // namespace osimskin::muscle
