// The fixture many tests and benchmarks start from: gait2392 (the Joint Reaction Loads
// tutorial's subject01) fitted with the MakeHuman template, and its walk, read and fitted once
// per program.
#pragma once

#include <filesystem>

#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::test {

// The shared data's folder of the walk (relative to data_dir()), for its other files.
inline constexpr const char* kGait2392Walk = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/";

struct FittedWalk {
  std::filesystem::path model_file;
  osim::Model model;
  osim::Motion motion;   // subject01_walk1_Kinematics.sto
  fit::FittedBody body;  // fit_body with the default options
};

const FittedWalk& fitted_gait2392_walk();

}  // namespace osimskin::test
