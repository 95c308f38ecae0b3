#include "osimskin/render/materials.hpp"

#include <string>

#include <fmt/format.h>

namespace osimskin::render::detail {

namespace {

// llvmpipe runs every instruction of a shader for every pixel, both sides of a branch included,
// so the background is three passes that each do only their own work where they are: the sky
// (colours from the vertices of a coarse screen grid), the floor (a quad under the fade radius
// with the grid) and the contact shadow (a quad over the occlusion map, multiplied in).

// The sky is shaded by the elevation of each view ray, so it meets the floor (which fades into
// the same horizon colour) at the true horizon with no seam. The gradient is smooth enough that
// a 16 x 16 grid of vertices carries it to well under one 8-bit step.
constexpr const char* kSkyVertex = R"(#version 330 core
uniform mat4 u_inverse_view_projection;
uniform vec3 u_top;
uniform vec3 u_horizon;
out vec3 v_colour;
const int kCells = 16;  // kSkyCells
const ivec2 kCorners[6] = ivec2[6](ivec2(0, 0), ivec2(1, 0), ivec2(0, 1), ivec2(0, 1), ivec2(1, 0), ivec2(1, 1));
void main() {
  int cell = gl_VertexID / 6;
  ivec2 g = ivec2(cell % kCells, cell / kCells) + kCorners[gl_VertexID % 6];
  vec2 ndc = vec2(g) * (2.0 / float(kCells)) - 1.0;
  vec4 near = u_inverse_view_projection * vec4(ndc, -1.0, 1.0);
  vec4 far = u_inverse_view_projection * vec4(ndc, 1.0, 1.0);
  vec3 dir = normalize(far.xyz / far.w - near.xyz / near.w);
  v_colour = mix(u_horizon, u_top, smoothstep(0.0, 0.6, dir.y));
  gl_Position = vec4(ndc, 1.0, 1.0);
}
)";

constexpr const char* kSkyFragment = R"(#version 330 core
in vec3 v_colour;
out vec4 o_colour;
void main() { o_colour = vec4(v_colour, 1.0); }
)";

// A rectangle on the floor plane (x0, z0, x1, z1), as a triangle strip of four vertices.
constexpr const char* kFloorVertex = R"(#version 330 core
uniform mat4 u_view_projection;
uniform vec4 u_rect;
uniform float u_height;
out vec2 v_xz;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  v_xz = mix(u_rect.xy, u_rect.zw, corner);
  gl_Position = u_view_projection * vec4(v_xz.x, u_height, v_xz.y, 1.0);
}
)";

// The floor, out to the radius where it has faded into the horizon (the sky below the horizon
// has that colour, so the floor looks endless).
constexpr const char* kFloorFragment = R"(#version 330 core
in vec2 v_xz;
uniform vec3 u_floor_colour;  // sRGB
uniform vec3 u_horizon;       // sRGB, what the floor fades into
uniform vec2 u_centre;        // x, z of the fade's centre
uniform float u_fade_radius;
out vec4 o_colour;
void main() {
  // Grid lines 1 m apart, antialiased by the pixel's footprint; between them a faint 0.5 m
  // checker gives scale without a second set of lines (cheaper on a software rasterizer).
  vec2 footprint = max(fwidth(v_xz), vec2(1e-6));
  vec2 dm = abs(fract(v_xz - 0.5) - 0.5) / footprint;
  float major = 1.0 - min(min(dm.x, dm.y) / 1.2, 1.0);
  vec2 cell = floor(v_xz * 2.0);
  float checker = mod(cell.x + cell.y, 2.0);
  vec3 colour = u_floor_colour * (1.0 - 0.16 * major - 0.025 * checker);
  float fade = smoothstep(0.45 * u_fade_radius, u_fade_radius, distance(v_xz, u_centre));
  o_colour = vec4(mix(colour, u_horizon, fade), 1.0);
}
)";

// The contact shadow over the occlusion map's rectangle, blended as a factor into the floor under
// it (dst * src), blurred by five taps and faded with the floor towards the horizon.
constexpr const char* kShadowDecalFragment = R"(#version 330 core
in vec2 v_xz;
uniform sampler2D u_shadow;
uniform vec4 u_shadow_rect;   // x0, z0, 1/width, 1/depth
uniform vec2 u_texel;         // one occlusion-map texel, in uv
uniform vec2 u_centre;
uniform float u_fade_radius;
out vec4 o_colour;
void main() {
  vec2 uv = (v_xz - u_shadow_rect.xy) * u_shadow_rect.zw;
  vec2 d = 1.5 * u_texel;
  float occ = 0.28 * texture(u_shadow, uv).r +
              0.18 * (texture(u_shadow, uv + vec2(d.x, d.y)).r + texture(u_shadow, uv + vec2(-d.x, d.y)).r +
                      texture(u_shadow, uv + vec2(d.x, -d.y)).r + texture(u_shadow, uv + vec2(-d.x, -d.y)).r);
  float fade = smoothstep(0.45 * u_fade_radius, u_fade_radius, distance(v_xz, u_centre));
  o_colour = vec4(vec3(1.0 - 0.75 * occ * (1.0 - fade)), 1.0);
}
)";

}  // namespace

Program sky_program() { return Program(kSkyVertex, kSkyFragment, "sky"); }
Program floor_program() { return Program(kFloorVertex, kFloorFragment, "floor"); }
Program shadow_decal_program() { return Program(kFloorVertex, kShadowDecalFragment, "shadow decal"); }

}  // namespace osimskin::render::detail
