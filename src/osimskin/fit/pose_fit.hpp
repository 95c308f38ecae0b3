// Steps 4-5 of the fit (fit.hpp) for a template of a given shape: the template placed on the
// model and scaled per segment, the pose matched to it (joint centres, then skin markers and
// bone samples), the head's and feet's corrections, the skin refinement, and the fitted body.
// Each step is a function of what the ones before returned; the report is built from them
// afterwards (fit.cpp).
#pragma once

#include <array>
#include <cstddef>
#include <optional>

#include "osimskin/fit/bone_containment.hpp"
#include "osimskin/fit/fit.hpp"

namespace osimskin::fit {

// The bone samples of the pose fit's steps.
struct FitBones {
  BoneCloud trunk;  // the trunk's and head's bones: pose matching and the head's correction
  BoneCloud feet;   // talus, calcaneus and toes: the feet's correction
  BoneCloud skin;   // every body's but the hands': the skin refinement
};

// The samples of the bodies the steps use, taken from the bone meshes read before they start:
// none with FitOptions::bone_weight 0; the feet's only with correct_feet, the skin's only with
// refine_skin.
FitBones sample_fit_bones(const osim::Model& model, const BodyMap& map, const FitOptions& options,
                          const BoneVertices& meshes);

struct SkinRefinementOutcome {
  SkinRefinementResult result;
  std::size_t bone_samples = 0;
  double seconds = 0.0;
  // Held out (FitOptions::holdout_folds): where the markers left out end up.
  int holdout_folds = 0;
  std::optional<std::array<double, 3>> holdout;  // RMSE, signed skin distance min and max, m
};

// What the pose fit's steps found besides FitResult's fields, for the report.
struct PoseFitOutcome {
  bool reposed = false;                               // segments the pose could not reach were turned
  std::optional<PartCorrection> head;                 // the head's correction
  bool feet_tried = false;                            // the feet's correction ran
  std::array<std::optional<PartCorrection>, 2> feet;  // right, left
  std::optional<SkinRefinementOutcome> refinement;
};

// Steps 4-5 for a template of a given shape: placement and scaling, pose matching, the head's
// and feet's corrections, the skin refinement, and the fitted body. `result` comes with the
// body map and correspondences set; its scaling, placements, markers, body and template are set.
PoseFitOutcome pose_fit(const osim::Model& model, const FitOptions& options, const FitBones& bones,
                        body::BodyTemplate tmpl, FitResult& result);

}  // namespace osimskin::fit
