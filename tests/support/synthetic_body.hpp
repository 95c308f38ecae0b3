// Synthetic skins for tests, benchmarks and demos when no fitted template is at hand: a chain of
// capsule-like tube segments bound to a chain of bodies (the shape of a limb or a whole
// articulated body), a box, an icosphere. Everything outward-wound and closed.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/fit/fitted_body.hpp"

namespace osimskin::test {

struct SimpleMesh {
  MatrixX3dR vertices;
  MatrixX3iR triangles;
};

// A closed tube along +X from 0 to segments * segment_length, flat caps with a centre vertex.
// Bodies: 0 = ground (no skin), segment s (0-based) = body s + 1, bind X_GB(q0) = translation
// (s * segment_length, 0, 0). Weights: rigid inside a segment; across each interior joint a
// smoothstep from parent to child over `blend` * segment_length centred on the joint.
// Vertices: (segments * rings_per_segment + 1) * ring_vertices + 2; triangles: 2 * ring_vertices *
// (segments * rings_per_segment + 1).
struct TubeChainSpec {
  int segments = 2;
  double segment_length = 0.3;
  double radius = 0.05;
  int ring_vertices = 32;
  int rings_per_segment = 16;
  double blend = 0.3;
  std::vector<std::string> body_names;  // segments + 1 names; empty: "ground", "segment1", ...
};
fit::FittedBody tube_chain(const TubeChainSpec& spec);

// X_GB of the chain's bodies (segments + 1, ground first) for one rotation per segment: segment
// s turns by joint_rotations[s] about its own start (s = 0: about the origin), in its parent's
// frame; all identity gives the bind pose.
std::vector<RigidTransform> tube_chain_ground_transforms(const TubeChainSpec& spec,
                                                         std::span<const Eigen::Matrix3d> joint_rotations);

// The joint centres of the chain in ground for those transforms: joint s (0-based, at the start of
// segment s) for s = 0..segments, the last being the end of the chain.
std::vector<Eigen::Vector3d> tube_chain_joint_centres(const TubeChainSpec& spec,
                                                      std::span<const RigidTransform> ground_transforms);

// An axis-aligned box (8 vertices, 12 triangles).
SimpleMesh box_mesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& half_extents);

// A sphere from an icosahedron split `levels` times (20 * 4^levels triangles), vertices on it.
SimpleMesh icosphere(int levels, double radius = 1.0, const Eigen::Vector3d& centre = Eigen::Vector3d::Zero());

// Both meshes in one (b's indices shifted).
SimpleMesh concatenate(const SimpleMesh& a, const SimpleMesh& b);

}  // namespace osimskin::test
