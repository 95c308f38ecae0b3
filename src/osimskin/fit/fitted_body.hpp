// The fitted body: a template skin bound to one OpenSim model, which every later stage
// (deformation, muscle activity, rendering, export) reuses. Produced by `osimskin fit`.
//
// Shapes and units (OpenSim: metres, ground frame, X forward, Y up, Z right):
//   rest_vertices   V x 3   the skin in the bind pose q0 (the fitted template's rest pose)
//   triangles       F x 3   0-based, outward (counter-clockwise seen from outside)
//   weight_bodies   V x 4   OpenSim body indices (into Model::bodies), -1 for unused slots
//   weight_values   V x 4   skin weights, non-negative, summing to 1 per vertex
//   bind            one X_GB(q0) per model body: the paper's bind transform, so a frame's bone
//                   transform is M_B(t) = X_GB(q(t)) * bind[B]^-1
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/geometry/mesh_arrays.hpp"

namespace osimskin::fit {

struct FittedBody {
  std::string template_name;            // "makehuman", "bash", or a test's name
  std::string model_name;               // the OpenSim model it was fitted to
  std::vector<std::string> body_names;  // the model's bodies, in Model::bodies order (checked on reuse)
  MatrixX3dR rest_vertices;
  MatrixX3iR triangles;
  MatrixX4iR weight_bodies;
  MatrixX4fR weight_values;
  Eigen::VectorXd q0;                // bind-pose coordinates (internal units), couplers applied
  std::vector<RigidTransform> bind;  // X_GB(q0), one per body

  std::size_t vertex_count() const { return static_cast<std::size_t>(rest_vertices.rows()); }
  std::size_t triangle_count() const { return static_cast<std::size_t>(triangles.rows()); }
};

// The body each vertex follows most (the largest weight), V entries.
std::vector<int> dominant_body(const FittedBody& body);

}  // namespace osimskin::fit
