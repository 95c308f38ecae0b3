// The array shapes every mesh kernel and mesh-holding type uses, one name each. Mesh arrays are
// row-major with one row per vertex (or triangle), so a V x 3 array is V contiguous (x, y, z)
// triples: what an OpenGL buffer or a glTF accessor takes without a copy. Positions are metres
// in the OpenSim ground frame (X forward, Y up, Z right) unless a kernel says otherwise.
#pragma once

#include <Eigen/Core>

namespace osimskin {

using MatrixX3dR = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;  // V x 3 points or vectors
using MatrixX3iR = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;  // F x 3 triangles, 0-based, outward winding
using MatrixX2iR = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;  // pairs (edges, joints)
using MatrixX2dR = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;  // V x 2 texture coordinates
using MatrixX4iR = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;     // V x 4 body indices (-1: unused slot)
using MatrixX4fR = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;   // V x 4 skin weights

}  // namespace osimskin
