#include "osimskin/deform/vertex_normals.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace osimskin::deform {

void vertex_normals(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles, std::span<float> out) {
  const Eigen::Index v = vertices.rows();
  if (out.size() != static_cast<std::size_t>(v) * 3) throw std::invalid_argument("vertex_normals: out must hold V x 3 floats");
  std::fill(out.begin(), out.end(), 0.0f);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const int a = triangles(f, 0), b = triangles(f, 1), c = triangles(f, 2);
    if (a < 0 || b < 0 || c < 0 || a >= v || b >= v || c >= v) {
      throw std::invalid_argument("vertex_normals: a triangle refers to a vertex outside the mesh");
    }
    const Eigen::Vector3d pa = vertices.row(a), pb = vertices.row(b), pc = vertices.row(c);
    const Eigen::Vector3f n = (pb - pa).cross(pc - pa).cast<float>();
    for (const int k : {a, b, c}) {
      float* o = &out[static_cast<std::size_t>(k) * 3];
      o[0] += n.x();
      o[1] += n.y();
      o[2] += n.z();
    }
  }
  for (std::size_t i = 0; i < out.size(); i += 3) {
    const float len = std::sqrt(out[i] * out[i] + out[i + 1] * out[i + 1] + out[i + 2] * out[i + 2]);
    if (len > 0.0f) {
      out[i] /= len;
      out[i + 1] /= len;
      out[i + 2] /= len;
    }
  }
}

}  // namespace osimskin::deform
