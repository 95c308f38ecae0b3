// Gathers the areas of influence per vertex (CSR), for skin_intensity (intensity.hpp).
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/muscle/intensity.hpp"

namespace osimskin::muscle {

SkinInfluence skin_influence(const osim::Model& model, const std::vector<MuscleArea>& areas, std::size_t vertex_count,
                             const std::vector<bool>& shown) {
  const std::size_t nm = model.muscles.size();
  if (areas.size() != nm) {
    throw std::invalid_argument(fmt::format("skin_influence: {} areas for {} muscles", areas.size(), nm));
  }
  if (!shown.empty() && shown.size() != nm) {
    throw std::invalid_argument(fmt::format("skin_influence: {} shown flags for {} muscles", shown.size(), nm));
  }
  SkinInfluence out;
  out.shown = shown.empty() ? std::vector<bool>(nm, true) : shown;
  out.max_force.resize(nm);
  for (std::size_t m = 0; m < nm; ++m) out.max_force[m] = model.muscles[m].max_isometric_force;

  // Count, prefix-sum, fill: muscles are visited in order, so each vertex's list is ascending.
  out.offsets.assign(vertex_count + 1, 0);
  for (std::size_t m = 0; m < nm; ++m) {
    if (!out.shown[m]) continue;
    const MuscleArea& area = areas[m];
    if (area.weights.size() != area.vertices.size()) {
      throw std::invalid_argument(fmt::format("skin_influence: area of {} has {} weights for {} vertices",
                                              model.muscles[m].name, area.weights.size(), area.vertices.size()));
    }
    for (int v : area.vertices) {
      if (v < 0 || static_cast<std::size_t>(v) >= vertex_count) {
        throw std::invalid_argument(
            fmt::format("skin_influence: area of {} holds vertex {} of {}", model.muscles[m].name, v, vertex_count));
      }
      ++out.offsets[static_cast<std::size_t>(v) + 1];
    }
  }
  for (std::size_t v = 0; v < vertex_count; ++v) out.offsets[v + 1] += out.offsets[v];
  out.muscles.resize(static_cast<std::size_t>(out.offsets.back()));
  out.weights.resize(out.muscles.size());
  std::vector<int> cursor(out.offsets.begin(), out.offsets.end() - 1);
  for (std::size_t m = 0; m < nm; ++m) {
    if (!out.shown[m]) continue;
    const MuscleArea& area = areas[m];
    for (std::size_t k = 0; k < area.vertices.size(); ++k) {
      const auto slot = static_cast<std::size_t>(cursor[static_cast<std::size_t>(area.vertices[k])]++);
      out.muscles[slot] = static_cast<int>(m);
      out.weights[slot] = area.weights[k];
    }
  }
  return out;
}

}  // namespace osimskin::muscle
