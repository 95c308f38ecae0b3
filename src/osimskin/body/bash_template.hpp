// BASH's own baseline model (mad-lab-fau/BASH-Model, data/baselineModel/) as a BodyTemplate:
// the SCAPE template surface rigged in Blender with one bone per body of the OpenSim model it
// was made for (info.txt: "runMaD_Scaled.osim"; the same 20 bodies as the Hamner running model)
// and 46 virtual markers placed on the skin.
//
// Files, as BASH itself reads them (src/model.cpp, LoadFixedModelData; src/io.h,
// ReadVectorDataFromFile: "count, then count entries"):
//   fix_mesh.obj               12 500 vertices, 24 996 triangles, already in the OpenSim frame
//                              (metres, Y up, X forward, Z right; the feet at y = -0.84, the top
//                              of the head at y = 1.00, the origin near the pelvis)
//   fix_weights_numVertex.txt  12500, then each vertex's influence count
//   fix_weights_jointIDs.txt   47904, then (joint index, weight index) pairs, vertex by vertex
//   fix_weights_values.txt     23952, then the weights
//   markers.obj                one object per marker, each with one vertex
//   baselineModel.dae          COLLADA 1.4 (Blender 2.80): the skin controller's joint names in
//                              index order (the joint indices above), their inverse bind
//                              matrices, and the node hierarchy
//   info.txt                   (optional) which OpenSim model the template was made for
// fix_mesh.obj replaces the DAE's own mesh because the importer BASH used reorders the DAE's
// vertices; its order is the one the weight files follow.
#pragma once

#include <filesystem>

#include "osimskin/body/template.hpp"

namespace osimskin::body {

// The template named "bash". Bones are the DAE's skin joints in index order (pelvis, torso,
// humerus_r, ulna_r, radius_r, hand_r, humerus_l, ... toes_l for the shared file), parented as
// the COLLADA nodes nest. A bone's head (and its entry in `joints`) is the origin of its bind
// pose, inverse(INV_BIND_MATRIX); its tail is the head of its connected child (Blender's
// "connect"), else head + Blender's tip vector, else the mean of its children's heads; its
// roll_reference is head + |bone| * (the bind frame's y axis made perpendicular to the bone).
// Weights as the weight files give them (at most 4 per vertex), normalised. InputError naming
// the file for a missing or malformed file, for counts that do not match (the first tokens,
// the mesh's vertex count, the number of joints), and for a skin that is not closed.
BodyTemplate load_bash_template(const std::filesystem::path& baseline_model_dir);

}  // namespace osimskin::body
