// Volume-preserving correction of a skinned pose, after Rohmer, Hahmann and Cani, "Exact volume
// preserving skinning with shape control" (SCA 2009): skinning by blended transforms gains or
// loses volume where a joint bends (linear blend skinning collapses the inside of a bend, dual
// quaternion skinning bulges its outside, and a blended-rotation SCAPE solve spreads both), so
// after any method the skin is moved along its normals in each joint's blend zone until the
// joint's volume is that of the rest pose.
//
// A joint j joins a parent body p and a child body c of the skin weights. Its influence on
// vertex i is s_ij = 4 w_ip w_ic (1 where the two weights are 1/2, 0 off the blend zone). Its
// zone is every triangle with a corner of some influence, each counted whole (a_tj = 1) unless
// several joints' zones overlap there, where a_tj is joint j's share of the triangle's mean
// influences. The joint's volume is that of the cone from the joint centre c_j to its zone,
//
//   V_j = 1/6 sum_t a_tj (v0 - c_j) . ((v1 - c_j) x (v2 - c_j)),
//
// which a rigid motion of either body about the joint centre leaves unchanged (the bodies' own
// triangles only turn about c_j), so V_j(t) - V_j(rest) is the volume the blending made or lost.
// The correction moves vertex i by sum_j a_j s_ij n_i (n_i its unit area-weighted normal) and
// solves for the joints' a by Newton's method on the m x m system J a = V(rest) - V(t),
// J_jk = sum_i s_ik n_i . dV_j/dv_i (joints overlap where three bodies blend), J and the normals
// taken once at the skin as the method left it (the chord method; the later steps re-measure
// only the volumes). Rohmer et al. shape the displacement by a user-drawn profile; here the
// profile is the influence itself, so the skin stays where one body alone carries it. An
// optional last scalar step (whole_skin), with the displacement field max_j s_ij, gives the whole
// skin its rest volume exactly (what the cone volumes of overlapping joints leave over).
//
// Shapes: rest skin V x 3, triangles F x 3 (outward winding, closed for the whole-skin step),
// bodies / weights V x 4 (fit::FittedBody); bones one rigid transform per body (M_B(t) of
// bone_transforms.hpp). Joint centres are given at rest and carried by the child's bone. apply()
// allocates nothing.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/LU>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::deform {

struct SkinJoint {
  int parent_body = -1;
  int child_body = -1;
  Eigen::Vector3d rest_centre = Eigen::Vector3d::Zero();  // in the rest skin's frame (ground at q0)
};

struct VolumeCorrectionOptions {
  int newton_steps = 3;     // joint solves per frame (each re-measures the volumes)
  bool whole_skin = false;  // the last scalar step on the whole skin's volume
  // m, a bound on each joint's a (over all the steps). At a joint flexed past 90 degrees
  // (elbow, knee) the crease's skin folds into itself, the cone volume counts a loss there, and
  // the full correction swelled the joint (Hamner run, elbow at 100 degrees: a = 11 mm, the
  // forearm's region 15 % over its rest volume, a swollen elbow to look at); 8 mm leaves it
  // looking fuller, not swollen, and meets the whole-body aim (run: SCAPE 4.6 % -> 1.6 %; 4 mm:
  // 2.6 %).
  double max_displacement = 0.008;
  double min_influence = 1e-3;  // s_ij below this is left out
};

struct VolumeCorrectionStats {
  double largest_displacement = 0.0;  // m, over the vertices, in the last apply()
  double volume_before = 0.0;         // m^3, the whole skin as the method left it (with whole_skin)
  double volume_after = 0.0;          // m^3, after the correction (with whole_skin)
};

class VolumeCorrection {
 public:
  VolumeCorrection() = default;
  // Precompute: the influences and the rest volumes. Joints whose two bodies share no blend zone
  // are dropped (joints() lists those kept).
  VolumeCorrection(Eigen::Ref<const MatrixX3dR> rest, Eigen::Ref<const MatrixX3iR> triangles,
                   Eigen::Ref<const MatrixX4iR> bodies, Eigen::Ref<const MatrixX4fR> weights,
                   std::span<const SkinJoint> joints, VolumeCorrectionOptions options = {});
  VolumeCorrection(const fit::FittedBody& body, std::span<const SkinJoint> joints,
                   VolumeCorrectionOptions options = {});

  // Moves skin (V x 3, the rest skin posed by any method with these bones) in place.
  void apply(std::span<const RigidTransform> bones, Eigen::Ref<MatrixX3dR> skin);

  const std::vector<SkinJoint>& joints() const { return joints_; }
  const VolumeCorrectionStats& last_stats() const { return stats_; }
  bool empty() const { return joints_.empty(); }

 private:
  struct Influence {
    int joint;
    double s;
  };
  struct WeightedTriangle {
    int triangle;
    double s;
  };
  void measure(Eigen::Ref<const MatrixX3dR> skin, bool with_jacobian);

  MatrixX3iR triangles_;
  std::vector<SkinJoint> joints_;
  VolumeCorrectionOptions options_;
  std::vector<int> vertex_start_;  // V + 1, CSR into vertex_influence_
  std::vector<Influence> vertex_influence_;
  std::vector<int> joint_start_;  // m + 1, CSR into joint_triangles_
  std::vector<WeightedTriangle> joint_triangles_;
  std::vector<int> moving_vertices_;   // vertices with some influence
  std::vector<int> normal_triangles_;  // the triangles around them
  std::vector<double> whole_field_;    // V, max_j s_ij
  Eigen::VectorXd rest_volume_;        // m
  double rest_whole_volume_ = 0.0;
  // Per-frame buffers.
  MatrixX3dR normals_, gradient_;
  std::vector<Eigen::Vector3d> centres_;
  Eigen::VectorXd volume_, step_, rhs_, total_;
  std::vector<char> held_;
  Eigen::MatrixXd jacobian_;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  MatrixX3dR start_;
  VolumeCorrectionStats stats_;
};

}  // namespace osimskin::deform
