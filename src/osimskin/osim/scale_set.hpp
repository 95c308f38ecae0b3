// OpenSim ScaleSet files (the Scale tool's *_scaleSet_applied.xml) and their application to a
// model, as OpenSim's Model::scale does it for the geometry that kinematics depends on.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

struct ScaleSet {
  std::map<std::string, Eigen::Vector3d> factors;  // body name -> x y z factors (applied entries only)
  std::vector<std::string> warnings;
};

// Reads the document's first element as the ScaleSet, as OpenSim does (a warning when it has
// another name).
ScaleSet read_scale_set(const std::filesystem::path& file);

// Scales, per body, component-wise: joint frame translations (the parent frame by the parent
// body's factors, the child frame by the child's), marker locations, path points (moving points'
// functions wrapped in a multiplier), wrap object placement, mass centres and mesh scale factors;
// CustomJoint translation functions other than the identity are multiplied by |axis| . s_parent
// (OpenSim's SpatialTransform::scale); couplers with a translational dependent by s_parent[0].
// Bodies without an entry are left as they are. InputError if an entry names no body.
void apply_scale_set(Model& model, const ScaleSet& scales, const std::filesystem::path& scale_file);

}  // namespace osimskin::osim
