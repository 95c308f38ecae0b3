// Which of a model's bodies are feet and hands, by name: the registration weights the skinning's
// per-body Procrustes fit gives the feet (so a planted foot stays planted).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace osimskin::deform {

// Whether an OpenSim body name is a foot segment: it contains (case-insensitively) "calcn",
// "talus", "toe" or "foot" (gait2392, Rajagopal, Hamner and BASH's rig all use calcn/talus/toes).
bool is_foot_body(std::string_view name);
// Whether it is a hand: it contains "hand" (every full-body model names its hands so).
bool is_hand_body(std::string_view name);

// One registration weight per body: foot_weight for foot bodies, 1 for the others.
std::vector<double> foot_emphasis_weights(const std::vector<std::string>& body_names, double foot_weight = 100.0);

}  // namespace osimskin::deform
