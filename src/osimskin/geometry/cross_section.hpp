// Cross-sections of a closed skin mesh by planes, to measure joint collapse: the smallest
// cross-section around a joint and the candy-wrapper loss along a twisted forearm (the artefact
// of linear blend skinning that dual quaternions remove; Kavan et al., ACM TOG 27(4), 2008,
// figure 2, and Lewis et al., SIGGRAPH 2000, figure 2).
//
// Slicing: a vertex is above the plane when (v - point) . normal >= 0 (so a vertex exactly on the
// plane counts as above, and every triangle with vertices on both sides crosses it in one segment
// between two of its edges). The segments chain into closed loops through the mesh edges they
// cross (a closed manifold mesh gives closed loops; chains that do not close are dropped). A
// loop's area is that of its polygon in the plane (shoelace, absolute).
//
// Which loop is the limb's: a plane through a knee also cuts the other leg, one through a shoulder
// the torso. The limb loop is the smallest-area loop that encloses the plane's reference point
// (the point on the bone axis, by an in-plane point-in-polygon test); if no loop encloses it (the
// bone has left the skin, as in a strong collapse) it is the loop whose centroid is nearest to the
// point. No loop at all gives area 0 and loop_count 0.
//
// Shapes: vertices V x 3, triangles F x 3 (row-major), metres; areas in m^2.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::geometry {

// The closed loops where the plane cuts the mesh, each an ordered polygon.
std::vector<std::vector<Eigen::Vector3d>> plane_section_loops(Eigen::Ref<const MatrixX3dR> vertices,
                                                              Eigen::Ref<const MatrixX3iR> triangles,
                                                              const Eigen::Vector3d& point,
                                                              const Eigen::Vector3d& unit_normal);

// The area of a planar polygon projected onto the plane with this normal.
double polygon_area(const std::vector<Eigen::Vector3d>& loop, const Eigen::Vector3d& unit_normal);

struct CrossSection {
  double area = 0.0;                                   // of the limb loop (m^2)
  double offset = 0.0;                                 // along the axis from the centre (min_cross_section)
  int loop_count = 0;                                  // loops in that plane
  bool encloses_axis = false;                          // the chosen loop contains the axis point
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // of the chosen loop's vertices
};

// The limb loop of one plane (see above).
CrossSection limb_cross_section(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                const Eigen::Vector3d& point, const Eigen::Vector3d& unit_normal);

// Around a joint: planes perpendicular to `axis` (normalised here) through centre + s axis for
// `samples` values of s evenly spaced in [-half_length, half_length] (samples >= 1; one sample is
// s = 0); the plane whose limb loop is smallest. With enclosing_only, a plane counts only when a
// loop encloses its axis point (no nearest-centroid fallback): on a real limb a plane can also
// cut a small closed fold or the tip of a bent joint beside the limb, which is no section of it;
// no plane counting gives loop_count 0 and area 0.
CrossSection min_cross_section(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                               const Eigen::Vector3d& centre, const Eigen::Vector3d& axis, double half_length,
                               int samples, bool enclosing_only = false);

// Candy wrapper along a bone from `start` to `end` (e.g. elbow to wrist centre), at rest and posed:
// at fractions s_k evenly spaced in [margin, 1 - margin] (samples >= 1) the limb loops of the
// planes perpendicular to each segment through start + s_k (end - start), and the smallest ratio
// posed area / rest area. 1 means no loss; LBS on a 180-degree forearm twist tends to 0. NaN when
// no plane cuts the rest mesh. With enclosing_only, a plane counts only when its limb loops, at
// rest and posed, enclose the axis point (as for min_cross_section); NaN when none does.
struct CandyWrapper {
  double min_ratio = 1.0;
  double at_fraction = 0.0;
  double rest_area = 0.0;
  double posed_area = 0.0;
};
CandyWrapper candy_wrapper(Eigen::Ref<const MatrixX3dR> rest_vertices, Eigen::Ref<const MatrixX3dR> posed_vertices,
                           Eigen::Ref<const MatrixX3iR> triangles, const Eigen::Vector3d& rest_start,
                           const Eigen::Vector3d& rest_end, const Eigen::Vector3d& posed_start,
                           const Eigen::Vector3d& posed_end, int samples, double margin = 0.1,
                           bool enclosing_only = false);

}  // namespace osimskin::geometry
