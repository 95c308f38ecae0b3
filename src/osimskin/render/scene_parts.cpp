#include "osimskin/render/scene_parts.hpp"

#include "osimskin/muscle/colour.hpp"

namespace osimskin::render {

std::vector<BoneMeshId> add_bone_meshes(Renderer& renderer, const osim::BoneMeshes& bones) {
  std::vector<BoneMeshId> out;
  for (const auto& b : bones.meshes) {
    const std::vector<float> p = to_floats(b.mesh.vertices);
    const std::vector<float> n =
        b.mesh.normals.rows() == b.mesh.vertices.rows() ? to_floats(b.mesh.normals) : std::vector<float>{};
    const std::span<const std::uint32_t> t(reinterpret_cast<const std::uint32_t*>(b.mesh.triangles.data()),
                                           static_cast<std::size_t>(b.mesh.triangles.size()));
    out.push_back({renderer.add_mesh(p, n, t), b.body});
  }
  return out;
}

void add_bones(View& view, std::span<const BoneMeshId> bones, const frames::Frame& frame) {
  for (const auto& [mesh, b] : bones) {
    MeshDraw d;
    d.mesh = mesh;
    d.model = to_matrix(frame.x_gb[static_cast<std::size_t>(b)]);
    if (b == 0) {
      d.colour = kGroundGeometryColour;
      d.material = Material::plastic;
      d.cast_shadow = false;
    } else {
      d.colour = kBoneColour;
    }
    view.meshes.push_back(d);
  }
}

void add_muscle_lines(View& view, const frames::Frame& frame, float radius) {
  const std::size_t muscles = frame.path_offsets.empty() ? 0 : frame.path_offsets.size() - 1;
  for (std::size_t m = 0; m < muscles; ++m) {
    const Rgb colour = muscle::muscle_line_colour(frame.activation[m]);
    for (std::size_t k = frame.path_offsets[m]; k + 1 < frame.path_offsets[m + 1]; ++k) {
      view.tubes.push_back({frame.path_points[k], frame.path_points[k + 1], radius, colour});
    }
    for (std::size_t k = frame.path_offsets[m]; k < frame.path_offsets[m + 1]; ++k) {
      // OpenSim marks path points; spheres of the tube's own radius round its joints on a wrap's
      // arc without beading it.
      const bool marked = k >= frame.path_point_marked.size() || frame.path_point_marked[k];
      view.spheres.push_back({frame.path_points[k], radius * (marked ? 1.25f : 1.0f), colour});
    }
  }
}

void add_markers(View& view, const frames::Frame& frame) {
  for (const auto& p : frame.markers) view.spheres.push_back({p, 0.009f, kMarkerColour});
}

void add_joint_centres(View& view, const frames::Frame& frame) {
  for (const auto& p : frame.joint_centres) view.spheres.push_back({p, 0.012f, kJointColour});
}

}  // namespace osimskin::render
