// Fitting a body template to an OpenSim model with no hand work (steps 1-3 of PIPELINE.md):
//  1. map the model's bodies to the template's bones (body_map.hpp);
//  2. find joint-centre correspondences (correspondences.hpp);
//  3. fit the template's shape targets so that its segment lengths match the model's, and its
//     mass the model's total mass (MakeHuman only; --no-shape turns it off);
//  4. scale each segment uniformly, not inherited down the hierarchy (eq. 1, segment_scaling.hpp);
//  5. align the model to the template by inverse kinematics on the joint centres, carry the
//     model's markers onto the skin (closest surface point), and solve the IK again with joint
//     centres and markers: q0, the coordinates in which the model takes the template's rest
//     pose, and X_GB(q0), the bind transforms.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "osimskin/body/template.hpp"
#include "osimskin/fit/body_map.hpp"
#include "osimskin/fit/correspondences.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/fit/hip_joints.hpp"
#include "osimskin/fit/skin_refinement.hpp"
#include "osimskin/fit/trunk_height.hpp"
#include "osimskin/fit/segment_scaling.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

struct FitOptions {
  std::string template_name = "makehuman";  // or "bash"
  bool fit_shape = true;
  std::optional<std::filesystem::path> body_map_file;
  std::filesystem::path data_dir;   // the shared data folder (templates live there)
  std::filesystem::path cache_dir;  // compiled template cache (empty: the default)
  double joint_weight = 10.0;       // IK weight of a joint-centre correspondence
  double marker_weight = 1.0;       // IK weight of a marker
  // Pose matching's pull of each joint's rotational coordinates towards the model's default
  // pose, per rad^2 (the root joint's are free): it settles what the targets leave nearly free,
  // a straight leg's roll about itself, at the default instead of wherever a small mismatch
  // of the template's leg with the model's hinge knee drives it (tens of degrees).
  double pose_prior_weight = 0.01;
  // IK weight of the trunk's and head's bone meshes lying under the skin (shared by each body's
  // samples; bone_containment.hpp); 0 turns it off.
  double bone_weight = 10.0;
  bool correct_head = true;         // fit the template's head and neck to the skull (needs bone_weight > 0)
  bool correct_feet = true;         // and each foot to its calcaneus, talus and toes
  bool refine_skin = true;          // move the skin onto the markers and over the bones (skin_refinement.hpp)
  SkinRefinementOptions skin_refinement;
  // With K > 1, the report also says where the markers end up when the skin is refined without
  // them (K folds, every K-th marker held out; skin_refinement.holdout): the honest measure of
  // the refined shape, since the refinement fits the skin to the markers it is given.
  int holdout_folds = 0;
  bool place_hips = true;           // move the template's hip joints to the model's width (hip_joints.hpp)
};

struct FitResult {
  FittedBody body;
  body::BodyTemplate fitted_template;  // the shaped and scaled template in the rest pose
  BodyMap map;
  std::vector<JointCorrespondence> correspondences;
  SegmentScaling scaling;
  std::vector<std::pair<std::string, Eigen::Vector3d>> virtual_markers;  // on the skin
  // Per model marker: empty for a skin marker, else why it is internal (internal_markers.hpp);
  // an internal marker is not matched to the skin and its virtual marker is meaningless.
  std::vector<std::string> internal_markers;
  HipPlacement hip_placement;  // hip joints moved to the model's width (hip_joints.hpp)
  TrunkStretch trunk_stretch;  // hips to shoulders matched to the model (trunk_height.hpp)
  nlohmann::json report;
};

// Loads the template named by options.template_name from options.data_dir (InputError naming
// what is missing) at the default shape.
body::BodyTemplate load_template(const FitOptions& options);

FitResult fit_body(const osim::Model& model, const FitOptions& options);

// When the fit's code was compiled: part of the key of cached fits, so that a rebuilt fit does
// not reuse fits made by an older one.
const char* fit_code_stamp();

// Fit files: the FittedBody in a compact binary form (magic, version, a JSON header with the
// names, then raw arrays), written atomically. read_fit checks the file against the model it is
// used with (same bodies) and refuses a stale or corrupt file with InputError.
void write_fit(const std::filesystem::path& file, const FittedBody& body, const nlohmann::json& report);
FittedBody read_fit(const std::filesystem::path& file);
void check_fit_matches_model(const FittedBody& body, const osim::Model& model, const std::filesystem::path& file);

}  // namespace osimskin::fit
