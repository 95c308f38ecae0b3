#include "osimskin/render/materials.hpp"

#include <string>

#include <fmt/format.h>

namespace osimskin::render::detail {

namespace {

// Unlit lines: the skins' wireframe (a skin's positions, one colour) and View::lines (per-vertex
// colours), written as given (sRGB), with an alpha for a wireframe that does not bury the skin.
constexpr const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_view_projection;
uniform int u_vertex_colour;
uniform vec3 u_colour;
uniform vec4 u_clip_plane;
out vec3 v_colour;
void main() {
  v_colour = u_vertex_colour == 1 ? a_colour : u_colour;
  gl_ClipDistance[0] = dot(u_clip_plane, vec4(a_position, 1.0));
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

constexpr const char* kLineFragment = R"(#version 330 core
in vec3 v_colour;
uniform float u_alpha;
out vec4 o_colour;
void main() { o_colour = vec4(v_colour, u_alpha); }
)";

}  // namespace

Program line_program() { return Program(kLineVertex, kLineFragment, "line"); }

}  // namespace osimskin::render::detail
