// The animated skin as glTF 2.0 (issue 7; the layout is documented in docs/gltf-muscle-activity.md).
//
// Axes and units need no conversion: glTF is right-handed, Y up, metres, and so is OpenSim's
// ground frame (X forward, Y up, Z to the subject's right); glTF's "front" (+Z) is then the
// subject's right side.
//
// Two forms:
//   skinned  one joint node per OpenSim body (node b = Model::bodies[b], ground the root), the
//            fitted skin bound with JOINTS_0 / WEIGHTS_0 and inverse bind matrices X_GB(q0)^-1,
//            the motion as node TRS animation; a viewer's LBS gives exactly osimskin's LBS.
//   baked    the same skeleton, plus the deformed skin of every sample (any --deform) as morph
//            targets driven by a one-hot weights animation, positions quantized to 16 bits
//            (KHR_mesh_quantization) and, unless disabled, meshopt-compressed.
// Muscle activity, when given: the OSIMSKIN_muscle_activity extension (influences, activations,
// the colour ramp: our page colours exactly as the renderer does) and, for generic viewers,
// COLOR_0 morph targets holding each sample's skin colour (three.js plays them).
#pragma once

#include <string>
#include <vector>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/export/gltf_document.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/intensity.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::exporter {

enum class GltfForm { skinned, baked };

struct MuscleActivity {
  muscle::SkinInfluence influence;
  Eigen::MatrixXd activations;  // samples x model muscles, in [0, 1]
  muscle::IntensityOptions intensity;
  muscle::ColourOptions colours;
  std::string source;  // the activation file, for the record
};

struct ExportScene {
  const osim::Model* model = nullptr;
  const fit::FittedBody* body = nullptr;
  std::vector<double> times;                 // K sample times, s, from 0 (the animation's clock)
  double time_offset = 0.0;                  // the motion's time at sample 0
  std::vector<RigidTransform> x_gb;          // K x bodies: X_GB at each sample, sample-major
  std::vector<float> baked;                  // baked form: K x V x 3 deformed skin positions, sample-major
  std::string deform;                        // the skinning method as run (baked), "lbs" (skinned)
  const MuscleActivity* activity = nullptr;  // optional
  std::vector<osim::BoneMesh> bones;         // optional (--bones): meshes in their bodies' frames
  bool muscle_lines = false;                 // --muscle-lines
  std::string motion_name;                   // for the record
};

struct GltfOptions {
  GltfForm form = GltfForm::skinned;
  bool meshopt = false;         // EXT_meshopt_compression on the big views (baked default)
  bool colour_fallback = true;  // COLOR_0 morph targets for generic viewers
};

// Builds the document. std::invalid_argument for inconsistent sizes (a bug, not user input).
gltf::Document build_gltf(const ExportScene& scene, const GltfOptions& options);

// Unit area-weighted vertex normals (geometry/vertex_normals.hpp) as glTF wants them: a vertex on
// no triangle gets (0, 1, 0), not zero. positions: V x 3 floats; normals: out, V x 3.
void vertex_normals(std::span<const float> positions, const MatrixX3iR& triangles, std::span<float> normals);

}  // namespace osimskin::exporter
