// The renderer's geometry primitives: vertex normals for meshes handed in without them, the unit
// cylinder and sphere that tubes, joints and markers are made of, and an orthographic projection.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace osimskin::render::detail {

// Area-weighted vertex normals. p: V x 3 positions (row-major floats); t: F x 3 triangles;
// returns V x 3 unit normals ((0, 0, 0) for a vertex on no triangle of nonzero area).
std::vector<float> vertex_normals(std::span<const float> p, std::span<const std::uint32_t> t);

// Unit cylinder (y 0..1, radius 1, open; `sides` around) and unit sphere (`slices` x `stacks`):
// positions and normals appended as V x 3 floats, triangles as F x 3 indices.
void unit_cylinder(int sides, std::vector<float>& p, std::vector<float>& n, std::vector<std::uint32_t>& t);
void unit_sphere(int slices, int stacks, std::vector<float>& p, std::vector<float>& n, std::vector<std::uint32_t>& t);

// OpenGL's orthographic projection of the box [l, r] x [b, t] x [-n, -f] in eye space.
Eigen::Matrix4f ortho(float l, float r, float b, float t, float n, float f);

}  // namespace osimskin::render::detail
