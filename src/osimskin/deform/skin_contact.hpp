// Contact between parts of the skin that skinning presses into each other: the crease of a bent
// knee or elbow, the buttocks in the gluteal cleft, the inner thighs at the groin, a hand against
// the hip. Skinning moves each part with its bones and knows nothing of the others, so where two
// parts meet their surfaces pass through each other, where real skin flattens against the other.
//
// Each pass finds the crossing triangle pairs (core/self_intersection.hpp) and moves the skin
// about them in two ways:
//
//  - Push. Two crossing triangles f and g each straddle the other's plane; a corner v of f behind
//    g's plane (signed distance s < 0 along g's unit outward normal n_g) whose own normal faces g
//    (n_v . n_g < 0) has entered g's part, and is pushed in along its own inward normal by
//
//      d_v = min(max_pass_push, share * (margin - s) / max(-n_v . n_g, 1/2)),
//
//    enough to clear g's plane; likewise g's corners against f. The share says who gives way:
//    a firm part (a hand or a foot, bone close under the skin) none to a soft one, which takes
//    the whole push; two parts alike half each. A corner whose projection falls more than one
//    triangle's size off g, or lies deeper than max_depth, is not taken as having entered there.
//    A firm corner that entered a soft triangle pushes that triangle's corners in instead, by
//    (margin - s) / max(n_u . n_g, 1/2) (a hand's small triangles against a thigh's large ones,
//    whose corners project far off the hand's; docs/quality.md gives what it changed).
//    The pushes are spread over a few rings with halving weight (a max-dilation), so a contact
//    becomes a smooth, flattened patch rather than a crumple of single vertices.
//  - Relax. The crossing triangles' corners and their ring, on soft parts and not pushed in this
//    pass (a dent against a firm part would be pulled back out), take two Jacobi steps
//    of the umbrella operator, x += 1/2 (mean of the ring - x), each step at most 2 max_pass_push
//    and all of a vertex's within max_push. This undoes the folds no push can (one part's skin
//    folded over itself, the two sheets' normals alike, as in the gluteal fold of an extended hip)
//    and evens out what the pushes left uneven.
//
// Passes repeat until no pair crosses or max_passes is spent. This is the contact surface of
// implicit skinning (Vaillant et al., "Implicit skinning: real-time skin deformation with contact
// modeling", SIGGRAPH 2013), reached by the penetration response of cloth simulation (Bridson,
// Fedkiw and Anderson, "Robust treatment of collisions, contact and friction for cloth
// animation", SIGGRAPH 2002) instead of by an implicit surface per part. It cannot mend a part
// buried deeper than max_push in another by itself. A hand, though, gives way: a running model's
// arms swing the hand into the hip and thigh further than soft tissue gives (the hand's bones
// themselves into the hip's skin in some frames; the template's hips are MakeHuman's average, not
// the runner's), where a real arm is stopped by the hip. What a soft triangle's corners can no longer take
// within max_push, the hand's arm takes: it is translated along the soft triangles' normals (their
// sum), by the deepest such remainder, at most max_pass_hand_shift a pass and max_hand_shift a
// frame, each vertex by its skin weight on the arm times how far along the arm it lies at rest (0
// at the shoulder, 1 from the wrist on: a small swing of the whole arm rather than a break at the
// wrist). The skin then leaves the hand's bones by as much; the translation is reported
// (max_hand_shift), and contact off keeps the skin on them. Pairs left are counted (pairs_after).
// The dents cost volume; skin_deformer.hpp gives it back.
//
// Only the first pass tests every triangle (bar pairs within one rigid part, rigid_parts); later
// ones refit the hierarchy and test the triangles the last pass moved, which gives the same pairs
// (two triangles that did not move cross as before). Pairs within one group of digits (the
// hands, one toes body) are left: digits touch their neighbours in every pose, and the quality
// measure does not count them either.
//
// Shapes: the fitted body's triangles F x 3 (outward winding); skin V x 3 in place. apply()
// allocates only while its buffers grow (the first frames).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "osimskin/deform/body_regions.hpp"
#include "osimskin/deform/body_roles.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::deform {

struct SkinContactOptions {
  int max_passes = 16;
  double margin = 0.0003;        // m, how far past the other's plane a pushed corner goes
  double max_depth = 0.02;       // m: a corner further behind a plane did not enter there
  double max_pass_push = 0.002;  // m, a corner's push in one pass (deeper contacts take several)
  double max_push = 0.02;        // m, a vertex's total push in a frame, and apart its relaxation's moves
  int spread_rings = 3;          // rings over which a push falls off by halves
  int relax_steps = 2;           // umbrella steps a pass, on the crossing corners and their ring
  double relax_rate = 0.5;
  // Whether the skinning carries a vertex wholly on one body rigidly with it (linear blend and
  // dual quaternion skinning, the volume correction too, but not SCAPE's solve): two triangles
  // one body carries then cannot cross, and the first pass does not test them.
  bool rigid_parts = false;
  // m: how far a yielding part's (a hand's) translation may run in a frame (0: never), and in a pass
  double max_hand_shift = 0.07;
  double max_pass_hand_shift = 0.006;
};

// The parts that are moved as wholes where a soft part cannot give enough (the arms, from the
// hands): per vertex its part (-1: none) and how much of the part's translation it takes.
struct YieldingParts {
  int count = 0;
  std::vector<int> part;
  std::vector<double> weight;
};

struct SkinContactStats {
  std::size_t pairs_before = 0;  // crossing pairs (outside the digits) that the skinning left
  std::size_t pairs_after = 0;   // and after the contact step
  int passes = 0;
  std::size_t moved_vertices = 0;
  double max_push = 0.0;        // m, the largest total push of a vertex
  double max_move = 0.0;        // m, the farthest a vertex moved (pushes and relaxation)
  double max_hand_shift = 0.0;  // m, the largest translation of a yielding part (a hand) in the frame
};

class SkinContact {
 public:
  // firm: per vertex, whether it is on a firm part (firm_vertices below); digits: per triangle,
  // its group of digits or -1 (triangle_digit_groups below).
  // yielding: the parts moved as wholes (hand_parts below); none by default.
  SkinContact(const fit::FittedBody& body, std::vector<bool> firm, std::vector<int> digits,
              SkinContactOptions options = {}, YieldingParts yielding = {});

  // again: the skin is the last apply()'s output moved since only where the skinning moves it
  // (the volume correction's zones), so the triangles that apply() moved are no longer carried
  // rigidly and the first pass tests them whole.
  void apply(Eigen::Ref<MatrixX3dR> skin, bool again = false);
  const SkinContactStats& last_stats() const { return stats_; }

 private:
  std::size_t find_pairs(Eigen::Ref<const MatrixX3dR> skin, bool first);
  void push(Eigen::Ref<MatrixX3dR> skin);
  void shift_parts(Eigen::Ref<MatrixX3dR> skin);
  void relax(Eigen::Ref<MatrixX3dR> skin);
  void vertex_normal(Eigen::Ref<const MatrixX3dR> skin, int v);
  void mark_moved(int v);

  MatrixX3iR triangles_;
  std::vector<bool> firm_;
  std::vector<int> digits_;
  std::vector<int> first_groups_;  // the digits' groups, then each rigid part's (rigid_parts)
  std::vector<int> groups_;        // the first pass's: first_groups_ less what an earlier apply moved
  SkinContactOptions options_;
  YieldingParts yielding_;
  std::vector<int> part_start_, part_vertices_;       // each yielding part's vertices (CSR)
  std::vector<Eigen::Vector3d> shift_sum_;            // per part: the pass's requests, summed
  std::vector<double> shift_need_, shift_total_;      // per part: the pass's largest request, the frame's path
  std::vector<Eigen::Vector3d> shift_;                // per part: the frame's translation
  std::vector<int> ring_start_, ring_;                // vertex neighbours (CSR)
  std::vector<int> vertex_start_, vertex_triangles_;  // triangles about each vertex (CSR)
  geometry::SelfIntersectionTree tree_;
  std::vector<std::pair<int, int>> pairs_, kept_, found_;
  // Per vertex: the pass's push, the frame's pushes and relaxation moves.
  std::vector<double> push_, total_, relaxed_total_;
  std::vector<char> pushed_, relaxed_, step_vertex_, moved_vertex_;
  std::vector<char> step_triangle_, moved_triangle_;
  std::vector<int> pushed_list_, frontier_, next_, relaxed_list_, step_vertices_;
  std::vector<int> step_triangles_, moved_triangles_;  // moved in the last step; in this apply
  std::size_t moved_vertices_ = 0;
  MatrixX3dR normals_, relaxed_to_, start_;
  SkinContactStats stats_;
};

// Per vertex: whether its dominant body is a hand or a foot (procrustes.hpp is_hand_body,
// is_foot_body).
std::vector<bool> firm_vertices(const osim::Model& model, const fit::FittedBody& body);
// Per triangle: the group of digits its dominant body (mesh_volume.hpp triangle_dominant_body)
// belongs to, or -1: every hand or finger body one group (the fingers of both hands may meet),
// each toes body one. Pairs within a group are the quality measure's digits too.
std::vector<int> triangle_digit_groups(const osim::Model& model, const fit::FittedBody& body);
// The arms as yielding parts: each hand body (is_hand_body) whose parent is not one, the bodies
// below it (fingers) and above it up to the first that carries another chain too (the torso); a
// vertex takes its skin weight on them times its place along the arm at rest (the shoulder joint
// 0, the wrist joint and beyond 1).
YieldingParts hand_parts(const osim::Model& model, const fit::FittedBody& body);

}  // namespace osimskin::deform
