#include "osimskin/render/primitives.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace osimskin::render::detail {

void unit_cylinder(int sides, std::vector<float>& p, std::vector<float>& n, std::vector<std::uint32_t>& t) {
  for (int i = 0; i <= sides; ++i) {
    const float a = 2.0f * std::numbers::pi_v<float> * static_cast<float>(i) / static_cast<float>(sides);
    for (float y : {0.0f, 1.0f}) {
      p.insert(p.end(), {std::cos(a), y, std::sin(a)});
      n.insert(n.end(), {std::cos(a), 0.0f, std::sin(a)});
    }
  }
  for (int i = 0; i < sides; ++i) {
    const auto b = static_cast<std::uint32_t>(2 * i);
    t.insert(t.end(), {b, b + 1, b + 2, b + 1, b + 3, b + 2});
  }
}

void unit_sphere(int slices, int stacks, std::vector<float>& p, std::vector<float>& n, std::vector<std::uint32_t>& t) {
  for (int j = 0; j <= stacks; ++j) {
    const float v = std::numbers::pi_v<float> * static_cast<float>(j) / static_cast<float>(stacks);
    for (int i = 0; i <= slices; ++i) {
      const float u = 2.0f * std::numbers::pi_v<float> * static_cast<float>(i) / static_cast<float>(slices);
      const float x = std::sin(v) * std::cos(u), y = std::cos(v), z = std::sin(v) * std::sin(u);
      p.insert(p.end(), {x, y, z});
      n.insert(n.end(), {x, y, z});
    }
  }
  const auto row = static_cast<std::uint32_t>(slices + 1);
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      const auto a = static_cast<std::uint32_t>(j) * row + static_cast<std::uint32_t>(i);
      t.insert(t.end(), {a, a + 1, a + row, a + 1, a + row + 1, a + row});
    }
  }
}

Eigen::Matrix4f ortho(float l, float r, float b, float t, float n, float f) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m(0, 0) = 2.0f / (r - l);
  m(1, 1) = 2.0f / (t - b);
  m(2, 2) = -2.0f / (f - n);
  m(0, 3) = -(r + l) / (r - l);
  m(1, 3) = -(t + b) / (t - b);
  m(2, 3) = -(f + n) / (f - n);
  return m;
}

}  // namespace osimskin::render::detail
