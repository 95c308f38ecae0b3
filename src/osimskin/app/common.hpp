// Loading shared by the subcommands, with the warnings they print.
#pragma once

#include <filesystem>

#include "osimskin/app/app.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::app {

// Reads a model and, when `scale_set` is not empty, applies that ScaleSet to it.
osim::Model load_model(const std::filesystem::path& model, const std::filesystem::path& scale_set);

// Reads a motion for `model`; reports the degrees/radians decision and what did not match.
osim::Motion load_motion(const osim::Model& model, const std::filesystem::path& motion, bool degrees, bool radians,
                         const GlobalOptions& g);

}  // namespace osimskin::app
