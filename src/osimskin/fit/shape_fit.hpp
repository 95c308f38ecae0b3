// Step 3 of the fit (fit.hpp): the MakeHuman template's shape fitted to the model's segment
// lengths and mass.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "osimskin/body/makehuman.hpp"
#include "osimskin/fit/correspondences.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

// Segment-length pairs between correspondences (indices into `cs`): each correspondence with
// the nearest one up its body's chain, and the roots' (those with none above) with each other.
// The same pairs as the scaling uses.
std::vector<std::pair<int, int>> segment_pairs(const osim::Model& model, const std::vector<JointCorrespondence>& cs);

struct ShapeFitOutcome {
  body::ShapeParameters shape;
  double rms_before = 0.0, rms_after = 0.0;  // segment-length residual before the mass step, m
  double mass_template = 0.0;
  std::vector<std::string> fitted;
};

// Least squares of segment lengths over height, proportions, gender and the segment-length
// measure targets (Gauss-Newton on the exact linearisation of the shape space, re-linearised),
// then the weight slider so that the body's mass (volume x 1000 kg/m^3, the density of the
// human body to within 5%) matches the model's. `fixed_gender`: the gender slider held there.
ShapeFitOutcome fit_shape(const body::MakeHumanAssets& assets, const osim::Model& model,
                          std::vector<JointCorrespondence>& cs, std::optional<double> fixed_gender = std::nullopt);

// The shape parameters as the fit report lists them.
nlohmann::json shape_json(const body::ShapeParameters& s);

}  // namespace osimskin::fit
