// Area-weighted vertex normals (each triangle's unnormalised normal, whose length is twice its
// area, summed at its corners; Gouraud 1971, the weighting studied by Max, "Weights for
// computing vertex normals from facet normals", JGT 1999), for any deformed skin, SCAPE's
// included, where no method carries normals along.
//
// Shapes: vertices V x 3 (row-major doubles), triangles F x 3 (0-based, counter-clockwise seen
// from outside), out V x 3 floats (row-major, caller-sized, what a renderer uploads). A vertex
// on no triangle, or only on degenerate ones, gets (0, 0, 0). No allocation.
#pragma once

#include <span>

#include "osimskin/deform/types.hpp"

namespace osimskin::deform {

void vertex_normals(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles, std::span<float> out);

}  // namespace osimskin::deform
