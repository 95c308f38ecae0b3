#include "osimskin/geometry/vertex_normals.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

#include <Eigen/Geometry>

namespace osimskin::geometry {
namespace {

// Row-major arrays as pointer and row stride (an Eigen::Ref may point into a wider array).
template <typename T>
struct Rows {
  T* data;
  std::size_t stride;
  T* row(std::size_t i) const { return data + stride * i; }
};

// V x 3 positions of scalar P, F x 3 indices of type I, sums into V x 3 values of scalar S: each
// triangle's normal in P, added in S. Then, if unit, each row divided by its length where it
// is not zero.
template <typename P, typename I, typename S>
void accumulate(Rows<const P> positions, std::size_t vertex_count, Rows<const I> triangles, std::size_t triangle_count,
                Rows<S> out, bool unit) {
  for (std::size_t v = 0; v < vertex_count; ++v) std::fill(out.row(v), out.row(v) + 3, S(0));
  for (std::size_t f = 0; f < triangle_count; ++f) {
    const I* t = triangles.row(f);
    for (int k = 0; k < 3; ++k) {
      if (t[k] < I(0) || static_cast<std::size_t>(t[k]) >= vertex_count) {
        throw std::invalid_argument("vertex normals: a triangle refers to a vertex outside the mesh");
      }
    }
    using Vec = Eigen::Matrix<P, 3, 1>;
    const Eigen::Map<const Vec> a(positions.row(static_cast<std::size_t>(t[0])));
    const Eigen::Map<const Vec> b(positions.row(static_cast<std::size_t>(t[1])));
    const Eigen::Map<const Vec> c(positions.row(static_cast<std::size_t>(t[2])));
    const Eigen::Matrix<S, 3, 1> n = (b - a).cross(c - a).template cast<S>();
    for (int k = 0; k < 3; ++k) Eigen::Map<Eigen::Matrix<S, 3, 1>>(out.row(static_cast<std::size_t>(t[k]))) += n;
  }
  if (!unit) return;
  for (std::size_t v = 0; v < vertex_count; ++v) {
    S* o = out.row(v);
    const S length = std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]);
    if (length > S(0)) {
      o[0] /= length;
      o[1] /= length;
      o[2] /= length;
    }
  }
}

template <typename P, typename I, typename S>
void flat(std::span<const P> vertices, std::span<const I> triangles, std::span<S> out) {
  if (vertices.size() % 3 != 0 || triangles.size() % 3 != 0 || out.size() != vertices.size()) {
    throw std::invalid_argument("vertex_normals: wants 3V vertex values, 3F indices and 3V outputs");
  }
  accumulate(Rows<const P>{vertices.data(), 3}, vertices.size() / 3, Rows<const I>{triangles.data(), 3},
             triangles.size() / 3, Rows<S>{out.data(), 3}, true);
}

template <typename T>
Rows<const T> rows_of(const Eigen::Ref<const Eigen::Matrix<T, Eigen::Dynamic, 3, Eigen::RowMajor>>& m) {
  return {m.data(), static_cast<std::size_t>(m.outerStride())};
}

}  // namespace

void area_weighted_normal_sums(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                               Eigen::Ref<MatrixX3dR> out) {
  if (out.rows() != vertices.rows())
    throw std::invalid_argument("area_weighted_normal_sums: out needs one row per vertex");
  accumulate(rows_of<double>(vertices), static_cast<std::size_t>(vertices.rows()), rows_of<int>(triangles),
             static_cast<std::size_t>(triangles.rows()),
             Rows<double>{out.data(), static_cast<std::size_t>(out.outerStride())}, false);
}

void unit_area_weighted_normals(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                Eigen::Ref<MatrixX3dR> out) {
  if (out.rows() != vertices.rows())
    throw std::invalid_argument("unit_area_weighted_normals: out needs one row per vertex");
  accumulate(rows_of<double>(vertices), static_cast<std::size_t>(vertices.rows()), rows_of<int>(triangles),
             static_cast<std::size_t>(triangles.rows()),
             Rows<double>{out.data(), static_cast<std::size_t>(out.outerStride())}, true);
}

void vertex_normals(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                    std::span<float> out) {
  if (out.size() != static_cast<std::size_t>(vertices.rows()) * 3)
    throw std::invalid_argument("vertex_normals: out must hold V x 3 floats");
  accumulate(rows_of<double>(vertices), static_cast<std::size_t>(vertices.rows()), rows_of<int>(triangles),
             static_cast<std::size_t>(triangles.rows()), Rows<float>{out.data(), 3}, true);
}

void vertex_normals(std::span<const float> vertices, std::span<const std::uint32_t> triangles, std::span<float> out) {
  flat(vertices, triangles, out);
}

void vertex_normals(std::span<const float> vertices, std::span<const int> triangles, std::span<float> out) {
  flat(vertices, triangles, out);
}

}  // namespace osimskin::geometry
