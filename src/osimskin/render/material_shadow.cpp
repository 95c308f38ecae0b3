#include "osimskin/render/materials.hpp"

#include <string>

#include <fmt/format.h>

namespace osimskin::render::detail {

namespace {

constexpr const char* kShadowVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_model;
uniform mat4 u_view_projection;
out float v_height;
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  v_height = world.y;
  gl_Position = u_view_projection * world;
}
)";

constexpr const char* kShadowFragment = R"(#version 330 core
in float v_height;
uniform float u_floor;
out vec4 o_occlusion;
void main() { o_occlusion = vec4(exp(-max(v_height - u_floor, 0.0) / 0.18), 0.0, 0.0, 1.0); }
)";

}  // namespace

Program shadow_program() { return Program(kShadowVertex, kShadowFragment, "shadow"); }

}  // namespace osimskin::render::detail
