// Area-weighted vertex normals: each triangle's unnormalised normal (v1 - v0) x (v2 - v0), whose
// length is twice its area, summed at its three corners (Gouraud 1971; the weighting studied by
// Max, "Weights for computing vertex normals from facet normals", JGT 1999). One kernel for
// every caller: the fit's refinement, the volume correction and contact move vertices along the
// double sums; the renderer and the glTF export upload unit float normals.
//
// Shapes: vertices V x 3, triangles F x 3 (0-based, counter-clockwise seen from outside), out
// V x 3, caller-sized, all row-major. A triangle's normal is computed in the vertices' precision
// and summed in the output's. A vertex on no triangle, or only on degenerate ones, gets
// (0, 0, 0): a caller whose format needs unit normals everywhere (glTF) picks one. On a closed
// mesh the sums' length at a vertex is 6 dV/dv there (the volume correction's slope). A triangle
// index outside [0, V) throws std::invalid_argument. No allocation.
#pragma once

#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

// The sums themselves (not unit), in double.
void area_weighted_normal_sums(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                               Eigen::Ref<MatrixX3dR> out);
// The sums made unit, in double.
void unit_area_weighted_normals(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                Eigen::Ref<MatrixX3dR> out);
// Unit normals as floats (what a renderer uploads): double vertices, V x 3 floats out.
void vertex_normals(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                    std::span<float> out);
// Unit normals of float vertices (3V floats) and flat triangle indices (3F), 3V floats out.
void vertex_normals(std::span<const float> vertices, std::span<const std::uint32_t> triangles, std::span<float> out);
void vertex_normals(std::span<const float> vertices, std::span<const int> triangles, std::span<float> out);

}  // namespace osimskin::geometry
