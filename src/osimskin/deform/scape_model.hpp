// A learned SCAPE pose model in the binary layout of BASH's SCAPE_pose.bin (layout:
// shared/docs/scape-model-format.md; BASH libSCAPE SCAPE_Model::readFromFile), and its pose
// deformation, eq. 3 of Schleicher et al. (GRAPP 2021, section 5.2) after SCAPE (Anguelov et
// al., SIGGRAPH 2005, section 3):
//
//   Q_f[i,j] = (dR_J0, dR_J1, 1) . a_f,i,j
//            = r0.x a[0] + r0.y a[1] + r0.z a[2] + r1.x a[3] + r1.y a[4] + r1.z a[5] + a[6]
//
// r0, r1 the twists of the two joints that drive triangle f (zero for -1), each projected onto
// its joint's PCA basis: r = B^T rho(R_part1^T R_part0), with rho the rotation vector (axis *
// angle). Sign: scape-model-format.md writes "-log(R_part1^T R_part0)", reading BASH's
// SquareMatrixND::getRotVec as log; getRotVec returns the rotation vector of the *transpose*
// ((m12 - m21, m20 - m02, m01 - m10) * angle / len), so BASH's -getRotVec(M) is the standard
// log(M), which is what is used here (and what the regression in a real file was fit against).
//
// Indices as BASH uses them: the triangle-to-joint pairs index the joint array, the joints'
// part0/part1 and the triangle-to-part list index the part array (the stored IDs are kept but
// not used to resolve anything).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::deform {

struct ScapePart {
  int id = 0;
  std::vector<int> vertices;   // into ScapeModel::vertices
  std::vector<int> triangles;  // into ScapeModel::triangles
  RigidTransform transform;    // as stored (translation, then row-major rotation)
};

struct ScapeJoint {
  int id = 0;
  int part0 = 0, part1 = 0;  // into ScapeModel::parts
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
};

// eigenvectors: numVecs x sizeOfVecs (one basis vector per row).
struct ScapePca {
  Eigen::VectorXd eigenvalues;
  Eigen::MatrixXd eigenvectors;
};

struct ScapeModel {
  std::filesystem::path file;                // where it was read from (for messages)
  MatrixX3dR vertices;                       // the SCAPE template, numV x 3
  MatrixX3iR triangles;                      // numT x 3
  std::vector<ScapePart> parts;              // numP
  MatrixX2iR triangle_joints;                // numT x 2, joint indices, -1 = none
  std::vector<double> regression;            // numT * 63: a_f[i][j][k] at ((f*3 + i)*3 + j)*7 + k
  std::vector<Eigen::Matrix3d> joint_bases;  // numJ PCA bases B (r = B^T rho)
  std::vector<ScapeJoint> joints;            // numJ
  std::vector<int> triangle_parts;           // numT, part index of each triangle
  std::vector<double> mean_gradient;         // numT * 9 in BASH's files (shape space; unused here)
  MatrixX3iR triangle_neighbours;            // as stored
  ScapePca shape_pca;
  MatrixX3iR manifold_triangles;  // the triangles BASH renders
  bool has_pose_pca = false;      // the optional tail (item 14)
  std::vector<double> mean_joint_angles;
  ScapePca pose_pca;
  bool has_mean_coefficients = false;
  std::vector<double> mean_coefficients;

  Eigen::Index vertex_count() const { return vertices.rows(); }
  Eigen::Index triangle_count() const { return triangles.rows(); }

  // Q_f of eq. 3 for the two (already projected) twists of triangle f's joints.
  Eigen::Matrix3d pose_deformation(Eigen::Index f, const Eigen::Vector3d& r0, const Eigen::Vector3d& r1) const;
};

// Reads a SCAPE_pose.bin. InputError naming the file, the byte offset and the item for a wrong
// header, a truncated item, a count or index out of range, counts that disagree, trailing bytes.
ScapeModel read_scape_model(const std::filesystem::path& file);
ScapeModel parse_scape_model(std::string_view bytes, const std::filesystem::path& name_for_errors);

// The rotation vector rho(R) = angle * axis (the standard matrix logarithm, |rho| <= pi).
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& r);

// One joint's twist, projected: B^T rho(R_part1^T R_part0).
Eigen::Vector3d scape_joint_twist(const Eigen::Matrix3d& r_part0, const Eigen::Matrix3d& r_part1,
                                  const Eigen::Matrix3d& basis);

// All joints' twists from the parts' rotations (numP in, numJ out). Allocation-free.
void scape_joint_twists(const ScapeModel& model, std::span<const Eigen::Matrix3d> part_rotations,
                        std::span<Eigen::Vector3d> out);

// All triangles' Q_f from the joints' twists (numJ in, numT out). Allocation-free.
void scape_pose_deformations(const ScapeModel& model, std::span<const Eigen::Vector3d> twists,
                             std::span<Eigen::Matrix3d> out);

}  // namespace osimskin::deform
