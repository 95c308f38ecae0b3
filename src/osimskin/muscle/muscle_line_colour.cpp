// Muscle line colour as OpenSim 4 draws it (colour.hpp).
#include <algorithm>
#include <cmath>

#include "osimskin/muscle/colour.hpp"

namespace osimskin::muscle {

Rgb muscle_line_colour(double activation) {
  // OpenSim's Muscle::computePathColor: Vec3(a, 0, 1 - a), a clamped to [0, 1].
  const double a = std::isnan(activation) ? 0.0 : std::clamp(activation, 0.0, 1.0);
  return {static_cast<float>(a), 0.0f, static_cast<float>(1.0 - a)};
}

}  // namespace osimskin::muscle
