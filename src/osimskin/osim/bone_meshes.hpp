// The model's bone geometry (the .vtp/.stl/.obj meshes its bodies attach), read once and
// expressed in each body's frame: scale factors and the mesh frame's offset applied, so one
// transform X_GB(q) per body poses every bone, as OpenSim draws its skeleton.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::osim {

struct BoneMesh {
  int body = 0;                // index into Model::bodies
  std::string mesh_file;       // as the model names it
  std::filesystem::path file;  // where it was found
  io::TriangleMesh mesh;       // in the body frame, metres
};

struct BoneMeshes {
  std::vector<BoneMesh> meshes;
  std::vector<std::string> missing;  // mesh files not found (the model still draws without them)
  std::size_t hidden = 0;            // meshes the model marks invisible: not loaded
};

// Looks every visible mesh up with io::find_geometry_file (beside the model, its Geometry folder, the
// extra folders, the shared data's OpenSim geometry); unreadable files throw InputError.
BoneMeshes load_bone_meshes(const Model& model, const std::filesystem::path& model_dir,
                            const std::vector<std::filesystem::path>& extra_dirs,
                            const std::filesystem::path& data_dir);

}  // namespace osimskin::osim
