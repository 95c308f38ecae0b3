// Shared matrix shapes of osimskin::deform. Every mesh array is row-major with one row per
// vertex (or triangle), as fit::FittedBody stores them, so a V x 3 array is V contiguous
// (x, y, z) triples in metres in the OpenSim ground frame (X forward, Y up, Z right).
#pragma once

#include <Eigen/Core>

#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

using fit::MatrixX3dR;  // V x 3 double, row-major
using fit::MatrixX3iR;  // F x 3 int, row-major (0-based vertex indices, outward winding)
using fit::MatrixX4iR;  // V x 4 int, row-major (body indices, -1 for an unused slot)
using fit::MatrixX4fR;  // V x 4 float, row-major (skin weights)
using MatrixX2iR = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;  // pairs (edges, joints)

}  // namespace osimskin::deform
