// The fitted skin refined to the model's markers and bones by a smooth displacement of its rest
// shape: the last step of the fit, after shape, scale and pose.
//
// The template's shape parameters and per-body scales get the proportions right but leave the
// surface 2-5 cm off the model's markers in places (the back's spinous-process markers, the
// elbows, the thigh clusters) and let parts of the model's bones stick out (sacrum, femoral
// heads, ribs). Here the rest vertices move by a displacement field d (V x 3) that minimises,
// per coordinate,
//
//   E(d) = sum_c w_c |b_c^T (v + d) - t_c|^2 + mu (l^4 d^T L^T M^-1 L d + d^T M d)
//
// with L the cotangent Laplacian and M the lumped mass of the rest skin (geometry/cotangent_
// laplacian.hpp): the thin-plate (bi-Laplacian) energy of Botsch and Sorkine, "On linear
// variational surface deformation methods" (IEEE TVCG 2008), eq. 11 with k = 2, plus a pull to
// zero that gives the field its reach l (a point pull fades over a few l). Each constraint c is
// a point of the skin (barycentric b_c on its closest triangle) and a target t_c moved along
// the skin's normal:
//
//   marker at signed distance s (positive outside):  s kept in [inside_band, outside_band],
//                                                    t = p + (s - clamp(s)) n
//   bone sample at s, required below -margin:        t = p + (s + margin) n when s > -margin
//
// Constraints are a hinge: the active set is found by re-projecting onto the displaced skin a
// few rounds (iterative closest point), and a constraint once active holds its point where it
// is satisfied, so the set only grows and the rounds settle. A SkinRefiner factorizes the
// matrix's fixed part once (precompute); each round adds the constraints' rank-one terms and
// refactorizes (CHOLMOD through Eigen, the pattern analysed once).
//
// Where two sheets of the skin lie close (the buttocks' cleft over the sacrum, the front of the
// neck under the chin), a displacement that differs across them makes the skin pass through
// itself. Such new pairs of intersecting triangles (geometry/self_intersection.hpp; pairs within
// one group of triangle_digits left, as digits touch anyway) are found after the solve, and the
// displacement is faded around them: halved on their corners, by less over the next two rings,
// again until no new pair is left (the rest skin had none there, so this ends). Pairs the
// template itself brought (the chin into the front of the neck, as it is posed) are then drawn
// apart: their corners move inward along their normals, half a millimetre a pass.

#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/bone_containment.hpp"
#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::fit {

struct SkinConstraint {
  int triangle = -1;
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double weight = 1.0;
};

// The precompute/solve pair for E(d) above.
class SkinRefiner {
 public:
  // rest: V x 3, triangles: F x 3. reach: l, m; stiffness: mu.
  SkinRefiner(const MatrixX3dR& rest, const MatrixX3iR& triangles, double reach, double stiffness);
  ~SkinRefiner();
  SkinRefiner(const SkinRefiner&) = delete;
  SkinRefiner& operator=(const SkinRefiner&) = delete;
  // The displacement (V x 3) minimising E for these constraints; zero for none.
  MatrixX3dR solve(const std::vector<SkinConstraint>& constraints);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SkinRefinementOptions {
  double reach = 0.03;          // l, m
  double stiffness = 10.0;      // mu
  double inside_band = 0.0;     // a marker may lie this far outside the skin at least, m (negative: inside)
  double outside_band = 0.010;  // and at most (a marker's centre sits on its base, 5-12 mm off the skin)
  double marker_weight = 3.0;   // per marker: a few markers against a region's many bone samples
  double bone_weight = 1.0;     // per bone sample
  int rounds = 6;
  bool untangle = true;  // fade the displacement where it makes the skin pass through itself
  // Per triangle, the group of digits it belongs to (the hands, one foot's toes) or -1: pairs
  // within one group are left (digits touch their neighbours), as the quality measure does.
  std::vector<int> triangle_digits;
};

struct SkinRefinementResult {
  double max_displacement = 0.0;  // m
  double rms_displacement = 0.0;  // m, over the vertices
  int rounds = 0;
  std::size_t marker_constraints = 0;  // active at the end
  std::size_t bone_constraints = 0;
  double bones_inside_before = 1.0;  // share of the bone samples inside the skin
  double bones_inside_after = 1.0;
  std::size_t intersecting_pairs_made = 0;  // self-intersecting triangle pairs the refinement made
  std::size_t intersecting_pairs_left = 0;  // left after untangling
  int untangle_passes = 0;
  std::size_t crossing_pairs_before = 0;  // crossing pairs after the untangling, the template's own
  std::size_t crossing_pairs_after = 0;   // left once the sheets are drawn apart
};

// Refines `vertices` in place. markers: skin markers in ground (the same frame as the skin);
// bones: samples posed by x (ground from body).
SkinRefinementResult refine_skin(MatrixX3dR& vertices, const MatrixX3iR& triangles,
                                 const std::vector<Eigen::Vector3d>& markers, const BoneCloud& bones,
                                 const std::vector<RigidTransform>& x, const SkinRefinementOptions& options);

}  // namespace osimskin::fit
