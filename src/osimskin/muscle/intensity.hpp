// Muscle intensity on the skin (step 6 of src/osimskin/README.md; Schleicher et al., GRAPP 2021, eq. 5):
//
//   i_F(t) = a_F(t) * Fmax_F / C_maxMeasure,      C_maxMeasure = 14 000 N,
//
// summed per vertex over the muscles whose areas of influence (areas.hpp) hold the vertex, each
// term weighted by the area's weight at the vertex (1 with hard areas, the paper's; the smooth
// falloff otherwise):
//
//   i(v, t) = sum_{F : v in A_F} w_F(v) * a_F(t) * Fmax_F / C_maxMeasure          (force scale)
//   i(v, t) = max_{F : v in A_F} w_F(v) * a_F(t)                                 (activation scale)
//
// The activation scale takes the maximum, not the sum, so that it stays in [0, 1] and reads as
// "the activation of the most active muscle here": a sum of overlapping activations (up to six
// muscles overlap on the thigh) has no physiological meaning. The force scale sums, as the paper
// does: forces of overlapping muscles add up under the skin.
//
// The per-vertex influences are gathered once (skin_influence, CSR), so a frame costs one pass
// over them (skin_intensity, allocation-free).
#pragma once

#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

#include "osimskin/muscle/areas.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::muscle {

enum class IntensityScale {
  force,       // eq. 5: sum of w * a_F * Fmax_F / C_maxMeasure (1 = C_maxMeasure newtons)
  activation,  // max of w * a_F over the muscles at the vertex, in [0, 1]
};

struct IntensityOptions {
  double max_measure = 14000.0;  // C_maxMeasure, N (force scale only); must be > 0
  IntensityScale scale = IntensityScale::force;
};

// Per-vertex muscle influence, CSR: for vertex v, entries offsets[v] .. offsets[v + 1] - 1 of
// muscles (index into Model::muscles, ascending per vertex) and weights (in (0, 1]). Only shown
// muscles have entries; `shown` records the selection it was built with (rebuild to change it).
struct SkinInfluence {
  std::vector<int> offsets;       // vertex_count + 1
  std::vector<int> muscles;       // offsets.back()
  std::vector<float> weights;     // offsets.back()
  std::vector<double> max_force;  // per model muscle: Fmax_F, N
  std::vector<bool> shown;        // per model muscle

  std::size_t vertex_count() const { return offsets.empty() ? 0 : offsets.size() - 1; }
  std::size_t muscle_count() const { return max_force.size(); }
};

// areas: one per model muscle (muscle_areas' output), vertices < vertex_count; shown: empty (all
// muscles) or one flag per model muscle. std::invalid_argument on mismatched sizes (a bug, not
// user input).
SkinInfluence skin_influence(const osim::Model& model, const std::vector<MuscleArea>& areas, std::size_t vertex_count,
                             const std::vector<bool>& shown = {});

// One frame. activation: one value per model muscle, in [0, 1] (a row of
// ResampledActivations::a); intensity: out, one per vertex (vertex_count). No allocation.
// InputError (where "max_measure") if options.max_measure is not a positive force;
// std::invalid_argument if the spans are too short.
void skin_intensity(const SkinInfluence& influence, std::span<const double> activation, const IntensityOptions& options,
                    std::span<float> intensity);

// A muscle list "a,b,c": which model muscles are shown (one flag per Model::muscles). Names are
// exact; `*` in a name matches any run of characters (`gas*_r`, `*_l`). Spaces around names are
// ignored. InputError (file empty, where "muscle list") for an empty list, or for a name or
// pattern that matches no muscle, suggesting the closest names of the model.
std::vector<bool> select_muscles(const osim::Model& model, std::string_view comma_list);

}  // namespace osimskin::muscle
