#include "osimskin/render/materials.hpp"

#include <string>

namespace osimskin::render::detail {

namespace {

// Shaders. Lighting is computed in linear light and written as sRGB (x^(1/2.2)), with no tone
// curve, so a colour handed in comes out as itself where it is fully lit from the front: the
// muscle colours of the legend are the colours on the skin.

// The lighting runs per pixel, and llvmpipe has no special function unit: pow is a logarithm
// and an exponential on each channel of each pixel, so the functions here cost less for the
// same result. The colours are made linear per vertex (they come per vertex).
constexpr const char* kLightingGlsl = R"(
uniform vec3 u_eye;
uniform vec3 u_light_direction[3];  // towards the light, unit
uniform vec3 u_light_colour[3];
uniform vec3 u_sky;
uniform vec3 u_ground;
uniform float u_wrap;       // wrapped diffuse: light reaches past the terminator (skin scatters)
uniform float u_scatter;    // warm tint in the wrapped band
uniform float u_specular;
uniform float u_shininess;
uniform float u_rim;

// x^(1/2.2) from square and fourth roots, to a tenth of an 8-bit step (fitted minimax).
vec3 to_srgb(vec3 c) {
  vec3 x = clamp(c, 0.0, 1.0);
  vec3 s = sqrt(x);
  vec3 q = sqrt(s);
  return 0.033466 * q + 1.240923 * s - 0.415013 * s * q + 0.141052 * x;
}

// x^n for a specular lobe (n well above 1, so only x near 1 matters): exp(n ln x) with ln x by
// its series about 1, one exponential where pow takes a logarithm too.
float lobe(float x, float n) {
  float d = max(x, 0.0) - 1.0;
  return exp2(1.442695 * n * d * (1.0 + d * (-0.5 + d * (1.0 / 3.0))));
}

vec3 shade(vec3 albedo, vec3 n, vec3 p) {  // albedo linear
  vec3 v = normalize(u_eye - p);
  float ndv = dot(n, v);
  if (ndv < 0.0) {  // two-sided: bone meshes are not all wound outward
    n = -n;
    ndv = -ndv;
  }
  vec3 colour = albedo * mix(u_ground, u_sky, 0.5 + 0.5 * n.y);
  float wrap_scale = 1.0 / (1.0 + u_wrap);
  for (int i = 0; i < 3; ++i) {
    vec3 l = u_light_direction[i];
    float ndl = dot(n, l);
    float wrapped = max((ndl + u_wrap) * wrap_scale, 0.0);
    float band = clamp(1.0 - abs(ndl) * 3.0, 0.0, 1.0) * step(-u_wrap, ndl);
    vec3 tint = mix(vec3(1.0), vec3(1.0, 0.55, 0.45), u_scatter * band);
    colour += albedo * u_light_colour[i] * wrapped * tint;
    vec3 h = normalize(l + v);
    colour += u_light_colour[i] * u_specular * lobe(dot(n, h), u_shininess) * step(0.0, ndl);
  }
  float facing = 1.0 - ndv;
  facing *= facing;
  colour += u_rim * u_sky * (facing * facing) * albedo;
  return colour;
}
)";

constexpr const char* kMeshVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform mat4 u_view_projection;
uniform int u_vertex_colour;
uniform vec3 u_colour;
uniform vec4 u_clip_plane;  // what is under the floor is hidden by it
out vec3 v_world;
out vec3 v_normal;
out vec3 v_albedo;          // linear
void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  gl_ClipDistance[0] = dot(u_clip_plane, world);
  v_world = world.xyz;
  v_normal = u_normal_matrix * a_normal;
  v_albedo = pow(max(u_vertex_colour == 1 ? a_colour : u_colour, vec3(0.0)), vec3(2.2));
  gl_Position = u_view_projection * world;
}
)";

constexpr const char* kLitFragmentHead = R"(#version 330 core
in vec3 v_world;
in vec3 v_normal;
in vec3 v_albedo;
uniform float u_opacity;
out vec4 o_colour;
)";
constexpr const char* kLitFragmentMain = R"(
void main() {
  vec3 n = normalize(v_normal);
  o_colour = vec4(to_srgb(shade(v_albedo, n, v_world)), u_opacity);
}
)";

struct MaterialParameters {
  float wrap, scatter, specular, shininess, rim;
};

MaterialParameters parameters(Material m) {
  switch (m) {
    case Material::skin: return {0.45f, 0.55f, 0.05f, 18.0f, 0.25f};
    case Material::bone: return {0.15f, 0.0f, 0.10f, 24.0f, 0.15f};
    case Material::plastic: return {0.10f, 0.0f, 0.25f, 48.0f, 0.10f};
  }
  return {0.2f, 0.0f, 0.1f, 24.0f, 0.1f};
}

}  // namespace

Program lit_program() {
  const std::string lit_fragment = std::string(kLitFragmentHead) + kLightingGlsl + kLitFragmentMain;
  return Program(kMeshVertex, lit_fragment, "mesh");
}

void set_lights(const Program& p, const Camera& c) {
  // Lights follow the camera so every view is lit alike: a warm key from above left in front,
  // a cool fill from the right, a rim from behind above.
  const Eigen::Vector3f f = (c.target - c.eye).normalized();
  Eigen::Vector3f right = f.cross(c.up);
  if (right.squaredNorm() < 1e-8f) right = f.cross(Eigen::Vector3f::UnitX());
  right.normalize();
  const Eigen::Vector3f up = right.cross(f);
  const Eigen::Vector3f key = (-f * 0.8f - right * 0.6f + up * 0.75f).normalized();
  const Eigen::Vector3f fill = (-f * 0.7f + right * 0.9f + up * 0.1f).normalized();
  const Eigen::Vector3f rim = (f * 0.9f + up * 0.6f + right * 0.2f).normalized();
  const float directions[9] = {key.x(), key.y(), key.z(), fill.x(), fill.y(), fill.z(), rim.x(), rim.y(), rim.z()};
  const float colours[9] = {0.80f, 0.76f, 0.70f, 0.26f, 0.29f, 0.34f, 0.30f, 0.30f, 0.32f};
  glUniform3fv(p.at("u_light_direction"), 3, directions);
  glUniform3fv(p.at("u_light_colour"), 3, colours);
  p.set("u_sky", Eigen::Vector3f(0.30f, 0.31f, 0.34f));
  p.set("u_ground", Eigen::Vector3f(0.16f, 0.14f, 0.13f));
  p.set("u_eye", c.eye);
}

void set_material(const Program& p, Material m) {
  const MaterialParameters q = parameters(m);
  p.set("u_wrap", q.wrap);
  p.set("u_scatter", q.scatter);
  p.set("u_specular", q.specular);
  p.set("u_shininess", q.shininess);
  p.set("u_rim", q.rim);
}

}  // namespace osimskin::render::detail
