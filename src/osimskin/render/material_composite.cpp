#include "osimskin/render/materials.hpp"

#include <string>

#include <fmt/format.h>

namespace osimskin::render::detail {

namespace {

// The scene over the background: the multisampled scene (premultiplied by its coverage, clear
// where it covers nothing) averaged per pixel and blended over the final image, which holds the
// background. SAMPLES is defined in front.
constexpr const char* kCompositeVertex = R"(#version 330 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));  // full-screen triangle
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

constexpr const char* kCompositeFragment = R"(
#if SAMPLES > 1
uniform sampler2DMS u_scene;
#else
uniform sampler2D u_scene;
#endif
out vec4 o_colour;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  vec4 sum = vec4(0.0);
  for (int i = 0; i < SAMPLES; ++i) sum += texelFetch(u_scene, p, i);
  o_colour = sum * (1.0 / float(SAMPLES));
}
)";

}  // namespace

Program composite_program(int samples) {
  return Program(kCompositeVertex, fmt::format("#version 330 core\n#define SAMPLES {}\n", samples) + kCompositeFragment,
                 "composite");
}

}  // namespace osimskin::render::detail
