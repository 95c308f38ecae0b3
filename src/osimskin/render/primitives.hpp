// The renderer's geometry primitives: the unit cylinder and sphere that tubes, joints and markers
// are made of, and an orthographic projection.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace osimskin::render::detail {

// Unit cylinder (y 0..1, radius 1, open; `sides` around) and unit sphere (`slices` x `stacks`):
// positions and normals appended as V x 3 floats, triangles as F x 3 indices.
void unit_cylinder(int sides, std::vector<float>& p, std::vector<float>& n, std::vector<std::uint32_t>& t);
void unit_sphere(int slices, int stacks, std::vector<float>& p, std::vector<float>& n, std::vector<std::uint32_t>& t);

// OpenGL's orthographic projection of the box [l, r] x [b, t] x [-n, -f] in eye space.
Eigen::Matrix4f ortho(float l, float r, float b, float t, float n, float f);

}  // namespace osimskin::render::detail
