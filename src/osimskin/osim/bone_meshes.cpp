#include "osimskin/osim/bone_meshes.hpp"

#include "osimskin/io/geometry_lookup.hpp"

namespace osimskin::osim {

BoneMeshes load_bone_meshes(const Model& model, const std::filesystem::path& model_dir,
                            const std::vector<std::filesystem::path>& extra_dirs,
                            const std::filesystem::path& data_dir) {
  BoneMeshes out;
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    for (const MeshGeometry& geo : model.bodies[b].geometry) {
      if (!geo.visible) {
        ++out.hidden;
        continue;
      }
      const auto file = io::find_geometry_file(geo.mesh_file, model_dir, extra_dirs, data_dir);
      if (!file) {
        out.missing.push_back(geo.mesh_file);
        continue;
      }
      BoneMesh bone{static_cast<int>(b), geo.mesh_file, *file, io::read_mesh(*file)};
      for (Eigen::Index v = 0; v < bone.mesh.vertices.rows(); ++v) {
        const Eigen::Vector3d p = bone.mesh.vertices.row(v).transpose().cwiseProduct(geo.scale_factors);
        bone.mesh.vertices.row(v) = geo.offset.apply(p).transpose();
      }
      // Normals follow the inverse transpose of the scaling, then the offset's rotation.
      for (Eigen::Index v = 0; v < bone.mesh.normals.rows(); ++v) {
        const Eigen::Vector3d n = bone.mesh.normals.row(v).transpose().cwiseQuotient(geo.scale_factors);
        bone.mesh.normals.row(v) = (geo.offset.rotation * n).normalized().transpose();
      }
      // A negative scale factor mirrors the mesh: flip the winding so it stays outward.
      if (geo.scale_factors.prod() < 0.0) bone.mesh.triangles.col(1).swap(bone.mesh.triangles.col(2));
      out.meshes.push_back(std::move(bone));
    }
  }
  return out;
}

}  // namespace osimskin::osim
