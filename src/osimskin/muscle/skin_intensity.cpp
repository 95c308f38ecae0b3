// Per-vertex muscle intensity for one frame (eq. 5 of Schleicher et al., GRAPP 2021; intensity.hpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/intensity.hpp"

namespace osimskin::muscle {

void skin_intensity(const SkinInfluence& influence, std::span<const double> activation, const IntensityOptions& options,
                    std::span<float> intensity) {
  const std::size_t nv = influence.vertex_count();
  if (activation.size() < influence.muscle_count()) {
    throw std::invalid_argument(
        fmt::format("skin_intensity: {} activations for {} muscles", activation.size(), influence.muscle_count()));
  }
  if (intensity.size() < nv) {
    throw std::invalid_argument(
        fmt::format("skin_intensity: room for {} intensities, {} vertices", intensity.size(), nv));
  }
  const int* off = influence.offsets.data();
  const int* mus = influence.muscles.data();
  const float* w = influence.weights.data();
  const double* a = activation.data();
  if (options.scale == IntensityScale::activation) {
    for (std::size_t v = 0; v < nv; ++v) {
      double i = 0.0;
      for (int k = off[v]; k < off[v + 1]; ++k) i = std::max(i, static_cast<double>(w[k]) * a[mus[k]]);
      intensity[v] = static_cast<float>(i);
    }
    return;
  }
  if (!(options.max_measure > 0.0) || !std::isfinite(options.max_measure)) {
    throw_input("", "max_measure", "expected C_maxMeasure as a positive force in N, got {}", options.max_measure);
  }
  // Fmax / C_maxMeasure folded in per entry: the muscle's force at full activation in units of
  // C_maxMeasure. Read straight from max_force (92 doubles, in cache) to stay allocation-free.
  const double* fmax = influence.max_force.data();
  const double inv = 1.0 / options.max_measure;
  for (std::size_t v = 0; v < nv; ++v) {
    double i = 0.0;
    for (int k = off[v]; k < off[v + 1]; ++k) i += static_cast<double>(w[k]) * a[mus[k]] * fmax[mus[k]];
    intensity[v] = static_cast<float>(i * inv);
  }
}

}  // namespace osimskin::muscle
