#include "osimskin/render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include <epoxy/gl.h>
#include <fmt/format.h>
#include <meshoptimizer.h>

namespace osimskin::render {

namespace {

// ---------------------------------------------------------------------------------------------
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

// llvmpipe runs every instruction of a shader for every pixel, both sides of a branch included,
// so the background is three passes that each do only their own work where they are: the sky
// (colours from the vertices of a coarse screen grid), the floor (a quad under the fade radius
// with the grid) and the contact shadow (a quad over the occlusion map, multiplied in).

// The sky is shaded by the elevation of each view ray, so it meets the floor (which fades into
// the same horizon colour) at the true horizon with no seam. The gradient is smooth enough that
// a 16 x 16 grid of vertices carries it to well under one 8-bit step.
constexpr int kSkyCells = 16;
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

constexpr float kWireframeAlpha = 0.35f;
constexpr Rgb kWireframeColour{0.16f, 0.12f, 0.11f};  // a dark warm brown: edges read over any muscle colour

constexpr int kShadowSize = 160;  // ~3 cm texels over a 4.5 m region; blurred anyway

// ---------------------------------------------------------------------------------------------

GLuint compile(GLenum type, const std::string& source, const char* name) {
  const GLuint shader = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(fmt::format("renderer: the {} shader does not compile: {}", name, log));
  }
  return shader;
}

class Program {
 public:
  Program() = default;
  Program(const std::string& vertex, const std::string& fragment, const char* name) {
    const GLuint vs = compile(GL_VERTEX_SHADER, vertex, name);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment, name);
    id_ = glCreateProgram();
    glAttachShader(id_, vs);
    glAttachShader(id_, fs);
    glLinkProgram(id_);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(id_, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[4096];
      glGetProgramInfoLog(id_, sizeof log, nullptr, log);
      throw std::runtime_error(fmt::format("renderer: the {} program does not link: {}", name, log));
    }
  }
  Program(Program&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  Program& operator=(Program&& o) noexcept {
    std::swap(id_, o.id_);
    return *this;
  }
  ~Program() {
    if (id_ != 0) glDeleteProgram(id_);
  }
  void use() const { glUseProgram(id_); }
  GLint at(const char* name) const { return glGetUniformLocation(id_, name); }
  void set(const char* name, int v) const { glUniform1i(at(name), v); }
  void set(const char* name, float v) const { glUniform1f(at(name), v); }
  void set(const char* name, const Eigen::Vector2f& v) const { glUniform2fv(at(name), 1, v.data()); }
  void set(const char* name, const Eigen::Vector3f& v) const { glUniform3fv(at(name), 1, v.data()); }
  void set(const char* name, const Eigen::Vector4f& v) const { glUniform4fv(at(name), 1, v.data()); }
  void set(const char* name, const Rgb& v) const { glUniform3fv(at(name), 1, v.data()); }
  void set(const char* name, const Eigen::Matrix4f& m) const { glUniformMatrix4fv(at(name), 1, GL_FALSE, m.data()); }
  void set(const char* name, const Eigen::Matrix3f& m) const { glUniformMatrix3fv(at(name), 1, GL_FALSE, m.data()); }

 private:
  GLuint id_ = 0;
};

struct GpuMesh {
  GLuint vao = 0, positions = 0, normals = 0, colours = 0, indices = 0;
  GLuint shadow_vao = 0, shadow_indices = 0;  // a simplified triangle set for the occlusion map
  GLsizei index_count = 0, shadow_index_count = 0;
  std::size_t vertex_count = 0;
  Eigen::AlignedBox3f bounds;
  std::vector<std::uint32_t> pending_triangles;  // a skin's, until its first pose simplifies them
};

void delete_mesh(GpuMesh& m) {
  const GLuint buffers[] = {m.positions, m.normals, m.colours, m.indices, m.shadow_indices};
  glDeleteBuffers(5, buffers);
  glDeleteVertexArrays(1, &m.vao);
  glDeleteVertexArrays(1, &m.shadow_vao);
  m = GpuMesh{};
}

void attribute(GLuint buffer, GLuint location, GLint size) {
  glBindBuffer(GL_ARRAY_BUFFER, buffer);
  glEnableVertexAttribArray(location);
  glVertexAttribPointer(location, size, GL_FLOAT, GL_FALSE, 0, nullptr);
}

// Area-weighted vertex normals, for meshes handed in without them.
std::vector<float> vertex_normals(std::span<const float> p, std::span<const std::uint32_t> t) {
  std::vector<float> n(p.size(), 0.0f);
  for (std::size_t f = 0; f + 2 < t.size(); f += 3) {
    const Eigen::Map<const Eigen::Vector3f> a(&p[3 * t[f]]), b(&p[3 * t[f + 1]]), c(&p[3 * t[f + 2]]);
    const Eigen::Vector3f fn = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) Eigen::Map<Eigen::Vector3f>(&n[3 * t[f + k]]) += fn;
  }
  for (std::size_t v = 0; v + 2 < n.size(); v += 3) {
    Eigen::Map<Eigen::Vector3f> m(&n[v]);
    const float len = m.norm();
    if (len > 0.0f) m /= len;
  }
  return n;
}

// Unit cylinder (y 0..1, radius 1, open) and unit sphere for tubes, joints and markers.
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

bool overlap(const std::array<int, 4>& a, const std::array<int, 4>& b) {  // x, y, width, height
  return a[0] < b[0] + b[2] && b[0] < a[0] + a[2] && a[1] < b[1] + b[3] && b[1] < a[1] + a[3];
}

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

struct Renderer::Impl {
  int width = 0, height = 0, samples = 1;
  // The scene (what stands on the floor) is drawn multisampled over a clear background, into
  // textures; the background (sky, floor, shadow) straight into the final image at one sample a
  // pixel (it has no edges to antialias). Compositing the one over the other then touches only
  // the rectangles the scene covers, where a plain resolve would touch every pixel.
  GLuint msaa_fbo = 0, msaa_colour = 0, msaa_depth = 0;  // textures
  GLuint resolve_fbo = 0, resolve_colour = 0;
  using Rect = std::array<int, 4>;  // x, y, width, height in OpenGL's pixels (origin bottom left)
  std::vector<Rect> drawn;          // the views' viewports since begin_frame
  std::vector<Rect> pending;        // what the scene covers, not yet composited (disjoint)
  // Where the scene has drawn since the multisampled image was last cleared: the next frame
  // clears only there (all of it at first), the rest being clear already.
  std::vector<Rect> dirty;
  bool dirty_known = false;
  GLuint shadow_fbo = 0, shadow_texture = 0;
  GLuint empty_vao = 0;
  Program lit, floor, shadow_decal, sky, shadow, line, composite;
  std::vector<GpuMesh> meshes;
  std::vector<GpuMesh> skins;
  // Tubes and spheres are built on the CPU into one batch per view: llvmpipe runs instanced
  // draws one instance at a time, which costs far more than the few thousand vertices.
  // Coarser ones for thin tubes and small spheres (muscle lines are a few pixels wide): a
  // finer one only where a coarser one's outline would stray by more than a quarter pixel.
  struct UnitMesh {
    std::vector<float> p, n;
    std::vector<std::uint32_t> t;
  };
  UnitMesh cylinders[3], spheres[3];  // 6, 8, 10 sides; 6x4, 8x6, 12x8
  std::vector<float> batch_p, batch_n, batch_c;  // reused per view
  std::vector<std::uint32_t> batch_t;
  GLuint batch_vao = 0, batch_buffers[4] = {0, 0, 0, 0};
  std::vector<float> line_p, line_c;  // View::lines, batched the same way (one draw per view)
  GLuint line_vao = 0, line_buffers[2] = {0, 0};
  std::vector<std::uint8_t> rows;   // readback, bottom-up

  Rgb sky_top{0.93f, 0.945f, 0.96f};
  Rgb horizon{0.80f, 0.815f, 0.83f};
  Rgb floor_colour{0.86f, 0.86f, 0.85f};

  GpuMesh upload(std::span<const float> p, std::span<const float> n, std::span<const std::uint32_t> t_in, bool dynamic) {
    // Triangle order for the post-transform vertex cache (Forsyth's algorithm in
    // meshoptimizer): software vertex processing is the bottleneck on llvmpipe, and a
    // cache-friendly order runs each vertex's shader about once instead of six times.
    std::vector<std::uint32_t> t(t_in.size());
    meshopt_optimizeVertexCache(t.data(), t_in.data(), t_in.size(), p.size() / 3);
    GpuMesh m;
    m.vertex_count = p.size() / 3;
    m.index_count = static_cast<GLsizei>(t.size());
    glGenVertexArrays(1, &m.vao);
    glBindVertexArray(m.vao);
    const GLenum usage = dynamic ? GL_STREAM_DRAW : GL_STATIC_DRAW;
    glGenBuffers(1, &m.positions);
    glBindBuffer(GL_ARRAY_BUFFER, m.positions);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.size() * sizeof(float)), p.empty() ? nullptr : p.data(), usage);
    attribute(m.positions, 0, 3);
    glGenBuffers(1, &m.normals);
    glBindBuffer(GL_ARRAY_BUFFER, m.normals);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n.size() * sizeof(float)), n.empty() ? nullptr : n.data(), usage);
    attribute(m.normals, 1, 3);
    if (dynamic) {
      glGenBuffers(1, &m.colours);
      glBindBuffer(GL_ARRAY_BUFFER, m.colours);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.size() * sizeof(float)), nullptr, usage);
      attribute(m.colours, 2, 3);
    }
    glGenBuffers(1, &m.indices);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.indices);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(t.size() * sizeof(std::uint32_t)), t.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);
    for (std::size_t v = 0; v + 2 < p.size(); v += 3) m.bounds.extend(Eigen::Vector3f(p[v], p[v + 1], p[v + 2]));
    // The occlusion map is coarse and blurred, so an eighth of the triangles draws the same shadow. The
    // simplified triangles index the same vertices, so a deforming skin's updates serve both;
    // a skin has no positions yet, so it is simplified in its first pose.
    if (dynamic) m.pending_triangles = std::move(t);
    else set_shadow_indices(m, p, t);
    return m;
  }

  void set_shadow_indices(GpuMesh& m, std::span<const float> p, std::span<const std::uint32_t> t) {
    std::vector<std::uint32_t> simple(t.size());
    // A mesh of lines or points only (OpenSim's axes.vtp, line.vtp) has no triangle to simplify;
    // meshoptimizer asserts on a target above the index count.
    if (t.size() >= 3) {
      const std::size_t target = std::min(t.size(), std::max<std::size_t>(3, (t.size() / 8) / 3 * 3));
      float error = 0.0f;
      simple.resize(meshopt_simplify(simple.data(), t.data(), t.size(), p.data(), p.size() / 3, 3 * sizeof(float), target,
                                     0.02f, 0, &error));
    }
    if (simple.empty()) simple.assign(t.begin(), t.end());
    if (m.shadow_vao == 0) {
      glGenVertexArrays(1, &m.shadow_vao);
      glGenBuffers(1, &m.shadow_indices);
    }
    glBindVertexArray(m.shadow_vao);
    attribute(m.positions, 0, 3);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.shadow_indices);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(simple.size() * sizeof(std::uint32_t)), simple.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);
    m.shadow_index_count = static_cast<GLsizei>(simple.size());
  }

  // Pending rectangles are kept disjoint (overlapping ones merged), so that no pixel is
  // composited twice.
  void add_pending(Rect a) {
    for (bool merged = true; merged;) {
      merged = false;
      for (std::size_t k = 0; k < pending.size(); ++k) {
        const Rect& b = pending[k];
        if (overlap(a, b)) {
          const int x0 = std::min(a[0], b[0]), y0 = std::min(a[1], b[1]);
          const int x1 = std::max(a[0] + a[2], b[0] + b[2]), y1 = std::max(a[1] + a[3], b[1] + b[3]);
          a = {x0, y0, x1 - x0, y1 - y0};
          pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(k));
          merged = true;
          break;
        }
      }
    }
    pending.push_back(a);
  }

  // The scene over the background in the final image, where it covers anything.
  void composite_pending() {
    if (pending.empty()) return;
    glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
    glViewport(0, 0, width, height);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_SCISSOR_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // premultiplied over
    composite.use();
    composite.set("u_scene", 0);
    const GLenum target = samples > 1 ? GL_TEXTURE_2D_MULTISAMPLE : GL_TEXTURE_2D;
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(target, msaa_colour);
    glBindVertexArray(empty_vao);
    for (const Rect& a : pending) {
      glScissor(a[0], a[1], a[2], a[3]);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glBindVertexArray(0);
    glBindTexture(target, 0);
    glDisable(GL_BLEND);
    glDisable(GL_SCISSOR_TEST);
    pending.clear();
  }

  void set_lights(const Program& p, const Camera& c) const {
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

  void set_material(const Program& p, Material m) const {
    const MaterialParameters q = parameters(m);
    p.set("u_wrap", q.wrap);
    p.set("u_scatter", q.scatter);
    p.set("u_specular", q.specular);
    p.set("u_shininess", q.shininess);
    p.set("u_rim", q.rim);
  }
};

Renderer::Renderer(int width, int height, int samples) : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) {
    throw std::invalid_argument(fmt::format("renderer: image size {}x{} is not in 1..16384", width, height));
  }
  Impl& r = *impl_;
  r.width = width;
  r.height = height;
  GLint max_samples = 1, max_colour_samples = 1, max_depth_samples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  glGetIntegerv(GL_MAX_COLOR_TEXTURE_SAMPLES, &max_colour_samples);
  glGetIntegerv(GL_MAX_DEPTH_TEXTURE_SAMPLES, &max_depth_samples);
  max_samples = std::min({max_samples, max_colour_samples, max_depth_samples});
  r.samples = std::clamp(samples, 1, std::max(1, static_cast<int>(max_samples)));

  glGenFramebuffers(1, &r.msaa_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  glGenTextures(1, &r.msaa_colour);
  glGenTextures(1, &r.msaa_depth);
  // Depth alone (no stencil): clearing or writing it needs no read of the stencil beside it.
  if (r.samples > 1) {
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, r.msaa_colour);
    glTexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, r.samples, GL_RGBA8, width, height, GL_TRUE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D_MULTISAMPLE, r.msaa_colour, 0);
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, r.msaa_depth);
    glTexImage2DMultisample(GL_TEXTURE_2D_MULTISAMPLE, r.samples, GL_DEPTH_COMPONENT24, width, height, GL_TRUE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D_MULTISAMPLE, r.msaa_depth, 0);
    glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, 0);
  } else {
    glBindTexture(GL_TEXTURE_2D, r.msaa_colour);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r.msaa_colour, 0);
    glBindTexture(GL_TEXTURE_2D, r.msaa_depth);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, width, height, 0, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, r.msaa_depth, 0);
    glBindTexture(GL_TEXTURE_2D, 0);
  }
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error("renderer: the multisampled framebuffer is incomplete");
  }
  glGenFramebuffers(1, &r.resolve_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, r.resolve_fbo);
  glGenRenderbuffers(1, &r.resolve_colour);
  glBindRenderbuffer(GL_RENDERBUFFER, r.resolve_colour);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r.resolve_colour);

  glGenFramebuffers(1, &r.shadow_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, r.shadow_fbo);
  glGenTextures(1, &r.shadow_texture);
  glBindTexture(GL_TEXTURE_2D, r.shadow_texture);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kShadowSize, kShadowSize, 0, GL_RED, GL_UNSIGNED_BYTE, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
  const float border[4] = {0, 0, 0, 0};
  glTexParameterfv(GL_TEXTURE_2D, GL_TEXTURE_BORDER_COLOR, border);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, r.shadow_texture, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  const std::string lit_fragment = std::string(kLitFragmentHead) + kLightingGlsl + kLitFragmentMain;
  r.lit = Program(kMeshVertex, lit_fragment, "mesh");
  r.floor = Program(kFloorVertex, kFloorFragment, "floor");
  r.shadow_decal = Program(kFloorVertex, kShadowDecalFragment, "shadow decal");
  r.sky = Program(kSkyVertex, kSkyFragment, "sky");
  r.shadow = Program(kShadowVertex, kShadowFragment, "shadow");
  r.line = Program(kLineVertex, kLineFragment, "line");
  r.composite = Program(kCompositeVertex, fmt::format("#version 330 core\n#define SAMPLES {}\n", r.samples) + kCompositeFragment, "composite");

  glGenVertexArrays(1, &r.empty_vao);

  const int sides[3] = {6, 8, 10}, slices[3] = {6, 8, 12}, stacks[3] = {4, 6, 8};
  for (int k = 0; k < 3; ++k) {
    unit_cylinder(sides[k], r.cylinders[k].p, r.cylinders[k].n, r.cylinders[k].t);
    unit_sphere(slices[k], stacks[k], r.spheres[k].p, r.spheres[k].n, r.spheres[k].t);
  }
  glGenVertexArrays(1, &r.batch_vao);
  glGenBuffers(4, r.batch_buffers);
  glBindVertexArray(r.batch_vao);
  for (GLuint k = 0; k < 3; ++k) attribute(r.batch_buffers[k], k, 3);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r.batch_buffers[3]);
  glGenVertexArrays(1, &r.line_vao);
  glGenBuffers(2, r.line_buffers);
  glBindVertexArray(r.line_vao);
  attribute(r.line_buffers[0], 0, 3);
  attribute(r.line_buffers[1], 2, 3);
  glBindVertexArray(0);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    throw std::runtime_error(fmt::format("renderer: OpenGL error 0x{:x} while setting up", e));
  }
}

Renderer::~Renderer() {
  Impl& r = *impl_;
  for (auto& m : r.meshes) delete_mesh(m);
  for (auto& m : r.skins) delete_mesh(m);
  glDeleteBuffers(4, r.batch_buffers);
  glDeleteVertexArrays(1, &r.batch_vao);
  glDeleteBuffers(2, r.line_buffers);
  glDeleteVertexArrays(1, &r.line_vao);
  glDeleteVertexArrays(1, &r.empty_vao);
  glDeleteTextures(1, &r.shadow_texture);
  const GLuint fbos[] = {r.msaa_fbo, r.resolve_fbo, r.shadow_fbo};
  glDeleteFramebuffers(3, fbos);
  const GLuint textures[] = {r.msaa_colour, r.msaa_depth};
  glDeleteTextures(2, textures);
  glDeleteRenderbuffers(1, &r.resolve_colour);
}

int Renderer::width() const { return impl_->width; }
int Renderer::height() const { return impl_->height; }
int Renderer::samples() const { return impl_->samples; }

int Renderer::add_mesh(std::span<const float> positions, std::span<const float> normals, std::span<const std::uint32_t> triangles) {
  if (positions.size() % 3 != 0 || triangles.size() % 3 != 0 || (!normals.empty() && normals.size() != positions.size())) {
    throw std::invalid_argument("renderer: add_mesh wants V x 3 positions (and normals) and F x 3 triangles");
  }
  const std::size_t v = positions.size() / 3;
  for (const std::uint32_t i : triangles) {
    if (i >= v) throw std::invalid_argument("renderer: add_mesh: a triangle refers to a vertex past the end");
  }
  std::vector<float> computed;
  if (normals.empty()) {
    computed = vertex_normals(positions, triangles);
    normals = computed;
  }
  impl_->meshes.push_back(impl_->upload(positions, normals, triangles, false));
  return static_cast<int>(impl_->meshes.size() - 1);
}

int Renderer::add_skin(std::span<const std::uint32_t> triangles, std::size_t vertex_count) {
  for (const std::uint32_t i : triangles) {
    if (i >= vertex_count) throw std::invalid_argument("renderer: add_skin: a triangle refers to a vertex past the end");
  }
  const std::vector<float> zeros(vertex_count * 3, 0.0f);
  impl_->skins.push_back(impl_->upload(zeros, zeros, triangles, true));
  return static_cast<int>(impl_->skins.size() - 1);
}

void Renderer::update_skin(int skin, std::span<const float> positions, std::span<const float> normals,
                           std::span<const float> colours) {
  if (skin < 0 || static_cast<std::size_t>(skin) >= impl_->skins.size()) throw std::invalid_argument("renderer: no such skin");
  GpuMesh& m = impl_->skins[static_cast<std::size_t>(skin)];
  const std::size_t n = m.vertex_count * 3;
  if (positions.size() != n || normals.size() != n || colours.size() != n) {
    throw std::invalid_argument(fmt::format("renderer: update_skin wants {} floats in each of positions, normals, colours", n));
  }
  const auto bytes = static_cast<GLsizeiptr>(n * sizeof(float));
  // Orphan then fill: the driver need not wait for draws still reading last frame's data.
  for (const auto& [buffer, data] : {std::pair{m.positions, positions.data()}, std::pair{m.normals, normals.data()},
                                     std::pair{m.colours, colours.data()}}) {
    glBindBuffer(GL_ARRAY_BUFFER, buffer);
    glBufferData(GL_ARRAY_BUFFER, bytes, nullptr, GL_STREAM_DRAW);
    glBufferSubData(GL_ARRAY_BUFFER, 0, bytes, data);
  }
  if (!m.pending_triangles.empty()) {
    impl_->set_shadow_indices(m, positions, m.pending_triangles);
    m.pending_triangles = {};
  }
  m.bounds.setEmpty();
  for (std::size_t v = 0; v + 2 < n; v += 3) m.bounds.extend(Eigen::Vector3f(positions[v], positions[v + 1], positions[v + 2]));
}

void Renderer::begin_frame(const Rgb& background) {
  Impl& r = *impl_;
  glDisable(GL_SCISSOR_TEST);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glViewport(0, 0, r.width, r.height);
  glBindFramebuffer(GL_FRAMEBUFFER, r.resolve_fbo);
  glClearColor(background[0], background[1], background[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  // Transparent: where the scene covers nothing, the background shows through.
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glClearDepth(1.0);
  if (!r.dirty_known) {
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    r.dirty_known = true;
  } else if (!r.dirty.empty()) {
    glEnable(GL_SCISSOR_TEST);
    for (const Impl::Rect& a : r.dirty) {
      glScissor(a[0], a[1], a[2], a[3]);
      glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    }
    glDisable(GL_SCISSOR_TEST);
  }
  r.dirty.clear();
  r.drawn.clear();
  r.pending.clear();
}

void Renderer::draw(const View& view) {
  Impl& r = *impl_;
  const Viewport& vp = view.viewport;
  if (vp.width <= 0 || vp.height <= 0) return;
  const float aspect = static_cast<float>(vp.width) / static_cast<float>(vp.height);
  const Eigen::Matrix4f view_projection = projection_matrix(view.camera, aspect) * view_matrix(view.camera);
  const auto skin_mesh = [&](const SkinDraw& s) -> const GpuMesh& {
    if (s.skin < 0 || static_cast<std::size_t>(s.skin) >= r.skins.size()) throw std::invalid_argument("renderer: no such skin");
    return r.skins[static_cast<std::size_t>(s.skin)];
  };
  const auto static_mesh = [&](const MeshDraw& m) -> const GpuMesh& {
    if (m.mesh < 0 || static_cast<std::size_t>(m.mesh) >= r.meshes.size()) throw std::invalid_argument("renderer: no such mesh");
    return r.meshes[static_cast<std::size_t>(m.mesh)];
  };

  // 1. Contact shadow: occluders seen from above into the occlusion map.
  Eigen::Vector4f shadow_rect(0, 0, 1, 1);
  Eigen::AlignedBox2f shadowed;  // x, z: where the map is not clear, blur included
  // From below, the floor is not seen (the sky is all round).
  const bool floor_seen = view.floor && view.camera.eye.y() > view.floor_height;
  if (floor_seen) {
    Eigen::AlignedBox3f region = view.shadow_region;
    if (region.isEmpty()) {
      region.extend(view.camera.target - Eigen::Vector3f(1.5f, 1.5f, 1.5f));
      region.extend(view.camera.target + Eigen::Vector3f(1.5f, 1.5f, 1.5f));
    }
    const float margin = 0.4f;
    const float x0 = region.min().x() - margin, x1 = region.max().x() + margin;
    const float z0 = region.min().z() - margin, z1 = region.max().z() + margin;
    shadow_rect = Eigen::Vector4f(x0, z0, 1.0f / (x1 - x0), 1.0f / (z1 - z0));
    // Looking down -Y with image x = world x and image y = world z, so uv = (x, z) mapped.
    Eigen::Matrix4f top = Eigen::Matrix4f::Zero();
    top(0, 0) = 1.0f;
    top(1, 2) = 1.0f;
    top(2, 1) = -1.0f;
    top(3, 3) = 1.0f;  // (x, z, -y)
    const Eigen::Matrix4f shadow_vp = ortho(x0, x1, z0, z1, -100.0f, 100.0f) * top;
    glBindFramebuffer(GL_FRAMEBUFFER, r.shadow_fbo);
    glViewport(0, 0, kShadowSize, kShadowSize);
    glDisable(GL_SCISSOR_TEST);
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendEquation(GL_MAX);
    r.shadow.use();
    r.shadow.set("u_view_projection", shadow_vp);
    r.shadow.set("u_floor", view.floor_height);
    r.shadow.set("u_model", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
    Eigen::AlignedBox3f occluders;
    for (const SkinDraw& s : view.skins) {
      const GpuMesh& m = skin_mesh(s);
      if (m.shadow_vao == 0) continue;  // never posed
      occluders.extend(m.bounds);
      glBindVertexArray(m.shadow_vao);
      glDrawElements(GL_TRIANGLES, m.shadow_index_count, GL_UNSIGNED_INT, nullptr);
    }
    if (view.skins.empty()) {  // bones inside a skin would darken nothing the skin does not
      for (const MeshDraw& d : view.meshes) {
        if (!d.cast_shadow) continue;
        const GpuMesh& m = static_mesh(d);
        for (int k = 0; k < 8; ++k) {
          occluders.extend((d.model * m.bounds.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k)).homogeneous()).head<3>());
        }
        r.shadow.set("u_model", d.model);
        glBindVertexArray(m.shadow_vao);
        glDrawElements(GL_TRIANGLES, m.shadow_index_count, GL_UNSIGNED_INT, nullptr);
      }
    }
    glBlendEquation(GL_FUNC_ADD);
    glDisable(GL_BLEND);
    // The decal need cover only the occluders' footprint, widened by the blur's reach (its taps
    // 1.5 texels out, each bilinear): elsewhere it would multiply the floor by one.
    if (!occluders.isEmpty()) {
      const Eigen::Vector2f reach(3.0f * (x1 - x0) / kShadowSize, 3.0f * (z1 - z0) / kShadowSize);
      const Eigen::Vector2f lo(occluders.min().x(), occluders.min().z()), hi(occluders.max().x(), occluders.max().z());
      shadowed = Eigen::AlignedBox2f(lo - reach, hi + reach).intersection(Eigen::AlignedBox2f(Eigen::Vector2f(x0, z0), Eigen::Vector2f(x1, z1)));
    }
  }

  // 2. The background, in the view's viewport (origin at the image's top left) of the final image.
  const Impl::Rect viewport{vp.x, r.height - vp.y - vp.height, vp.width, vp.height};
  glBindFramebuffer(GL_FRAMEBUFFER, r.resolve_fbo);
  glViewport(viewport[0], viewport[1], viewport[2], viewport[3]);
  glScissor(viewport[0], viewport[1], viewport[2], viewport[3]);
  glEnable(GL_SCISSOR_TEST);
  glDisable(GL_DEPTH_TEST);
  glDepthMask(GL_FALSE);
  r.sky.use();
  r.sky.set("u_top", r.sky_top);
  r.sky.set("u_inverse_view_projection", Eigen::Matrix4f(view_projection.inverse()));
  r.sky.set("u_horizon", r.horizon);
  glBindVertexArray(r.empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 6 * kSkyCells * kSkyCells);
  if (floor_seen) {
    const Eigen::Vector3f c = view.camera.target;
    const float radius = std::max(6.0f, 2.5f * (view.camera.eye - view.camera.target).norm());
    const Eigen::Vector2f centre(c.x(), c.z());
    r.floor.use();
    r.floor.set("u_view_projection", view_projection);
    r.floor.set("u_rect", Eigen::Vector4f(c.x() - radius, c.z() - radius, c.x() + radius, c.z() + radius));
    r.floor.set("u_height", view.floor_height);
    r.floor.set("u_floor_colour", r.floor_colour);
    r.floor.set("u_horizon", r.horizon);
    r.floor.set("u_centre", centre);
    r.floor.set("u_fade_radius", radius);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    // The contact shadow, multiplied into the floor.
    if (!shadowed.isEmpty()) {
      r.shadow_decal.use();
      r.shadow_decal.set("u_view_projection", view_projection);
      r.shadow_decal.set("u_rect", Eigen::Vector4f(shadowed.min().x(), shadowed.min().y(), shadowed.max().x(), shadowed.max().y()));
      r.shadow_decal.set("u_height", view.floor_height);
      r.shadow_decal.set("u_shadow_rect", shadow_rect);
      r.shadow_decal.set("u_texel", Eigen::Vector2f(1.0f / kShadowSize, 1.0f / kShadowSize));
      r.shadow_decal.set("u_centre", centre);
      r.shadow_decal.set("u_fade_radius", radius);
      r.shadow_decal.set("u_shadow", 0);
      glActiveTexture(GL_TEXTURE0);
      glBindTexture(GL_TEXTURE_2D, r.shadow_texture);
      glEnable(GL_BLEND);
      glBlendFunc(GL_ZERO, GL_SRC_COLOR);
      glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
      glDisable(GL_BLEND);
    }
  }
  glDepthMask(GL_TRUE);

  // 3. The scene, multisampled, over a clear background. begin_frame cleared it; a view over an
  // earlier one replaces what that drew here.
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  if (std::any_of(r.drawn.begin(), r.drawn.end(), [&](const Impl::Rect& d) { return overlap(d, viewport); })) {
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  }
  r.drawn.push_back(viewport);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  // What the scene covers on screen, for compositing: the projected corners of each part's
  // bounds (all of the viewport where a corner is behind the eye).
  Eigen::AlignedBox2f covered;
  bool covers_all = false;
  const auto cover = [&](const Eigen::AlignedBox3f& box, const Eigen::Matrix4f& model) {
    if (box.isEmpty() || covers_all) return;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3f corner = box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k));
      const Eigen::Vector4f clip = view_projection * (model * corner.homogeneous());
      if (clip.w() < 1e-6f) {
        covers_all = true;
        return;
      }
      covered.extend(Eigen::Vector2f(clip.x() / clip.w(), clip.y() / clip.w()));
    }
  };
  const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
  for (const SkinDraw& s : view.skins) cover(skin_mesh(s).bounds, identity);
  for (const MeshDraw& d : view.meshes) cover(static_mesh(d).bounds, d.model);
  {
    Eigen::AlignedBox3f parts;
    for (const TubeDraw& t : view.tubes) {
      const Eigen::Vector3f pad = Eigen::Vector3f::Constant(t.radius);
      parts.extend(t.a - pad).extend(t.a + pad).extend(t.b - pad).extend(t.b + pad);
    }
    for (const SphereDraw& t : view.spheres) {
      const Eigen::Vector3f pad = Eigen::Vector3f::Constant(t.radius);
      parts.extend(t.centre - pad).extend(t.centre + pad);
    }
    for (const LineDraw& l : view.lines) parts.extend(l.a).extend(l.b);
    cover(parts, identity);
  }
  if (covers_all || !covered.isEmpty()) {
    Impl::Rect rect = viewport;
    if (!covers_all) {
      // Two pixels of margin: lines are a pixel wide and samples lie anywhere in their pixel.
      const auto px = [](float ndc, int origin, int size) { return static_cast<float>(origin) + (0.5f * ndc + 0.5f) * static_cast<float>(size); };
      const float fx0 = std::floor(px(covered.min().x(), viewport[0], viewport[2])) - 2.0f;
      const float fy0 = std::floor(px(covered.min().y(), viewport[1], viewport[3])) - 2.0f;
      const float fx1 = std::ceil(px(covered.max().x(), viewport[0], viewport[2])) + 2.0f;
      const float fy1 = std::ceil(px(covered.max().y(), viewport[1], viewport[3])) + 2.0f;
      // Clamped in floats first: a part far off screen projects to huge coordinates.
      const auto clamp = [](float v, int lo, int hi) { return static_cast<int>(std::clamp(v, static_cast<float>(lo), static_cast<float>(hi))); };
      const int x0 = clamp(fx0, viewport[0], viewport[0] + viewport[2]), x1 = clamp(fx1, viewport[0], viewport[0] + viewport[2]);
      const int y0 = clamp(fy0, viewport[1], viewport[1] + viewport[3]), y1 = clamp(fy1, viewport[1], viewport[1] + viewport[3]);
      rect = {x0, y0, x1 - x0, y1 - y0};
    }
    if (rect[2] > 0 && rect[3] > 0) {
      r.add_pending(rect);
      r.dirty.push_back(rect);
    }
  }
  // The floor hides what is under it: a clip plane at its height does what its depth would.
  const Eigen::Vector4f clip_plane = floor_seen ? Eigen::Vector4f(0.0f, 1.0f, 0.0f, -view.floor_height) : Eigen::Vector4f(0, 0, 0, 1);
  glEnable(GL_CLIP_DISTANCE0);

  // Opaque: bone meshes, tubes, spheres, opaque skins.
  r.lit.use();
  r.lit.set("u_view_projection", view_projection);
  r.lit.set("u_clip_plane", clip_plane);
  r.set_lights(r.lit, view.camera);
  r.lit.set("u_opacity", 1.0f);
  r.lit.set("u_vertex_colour", 0);
  for (const MeshDraw& d : view.meshes) {
    const GpuMesh& m = static_mesh(d);
    r.set_material(r.lit, d.material);
    r.lit.set("u_model", d.model);
    const Eigen::Matrix3f normal_matrix = d.model.topLeftCorner<3, 3>().inverse().transpose();
    r.lit.set("u_normal_matrix", normal_matrix);
    r.lit.set("u_colour", d.colour);
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
  }
  r.lit.set("u_model", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
  r.lit.set("u_normal_matrix", Eigen::Matrix3f(Eigen::Matrix3f::Identity()));
  r.lit.set("u_vertex_colour", 1);
  r.set_material(r.lit, Material::skin);
  // A skin is closed and wound outward: its back faces are hidden, and culling them halves the
  // triangles the (software) rasterizer sees.
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);
  // Wireframe: the skin's front-facing edges again as lines, pulled towards the eye so they win
  // the depth test against their own surface, blended so the colours still show through.
  const auto wireframe = [&](const GpuMesh& m) {
    r.line.use();
    r.line.set("u_view_projection", view_projection);
    r.line.set("u_clip_plane", clip_plane);
    r.line.set("u_vertex_colour", 0);
    r.line.set("u_colour", kWireframeColour);
    r.line.set("u_alpha", kWireframeAlpha);
    glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
    glEnable(GL_POLYGON_OFFSET_LINE);
    glPolygonOffset(-1.0f, -1.0f);
    glDepthMask(GL_FALSE);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthFunc(GL_LEQUAL);
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDepthMask(GL_TRUE);
    glDisable(GL_POLYGON_OFFSET_LINE);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    r.lit.use();
  };
  for (const SkinDraw& s : view.skins) {
    if (s.opacity < 1.0f) continue;
    const GpuMesh& m = skin_mesh(s);
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
    if (view.wireframe) wireframe(m);
  }
  glDisable(GL_CULL_FACE);

  if (!view.tubes.empty() || !view.spheres.empty()) {
    r.batch_p.clear();
    r.batch_n.clear();
    r.batch_c.clear();
    r.batch_t.clear();
    const auto append = [&](const Impl::UnitMesh& unit, const Eigen::Matrix3f& basis, const Eigen::Vector3f& origin,
                            const Eigen::Matrix3f& normal_basis, const Rgb& colour) {
      const auto base = static_cast<std::uint32_t>(r.batch_p.size() / 3);
      const std::vector<float>& p = unit.p;
      const std::vector<float>& n = unit.n;
      for (std::size_t v = 0; v < p.size(); v += 3) {
        const Eigen::Vector3f w = origin + basis * Eigen::Vector3f(p[v], p[v + 1], p[v + 2]);
        const Eigen::Vector3f m = normal_basis * Eigen::Vector3f(n[v], n[v + 1], n[v + 2]);
        r.batch_p.insert(r.batch_p.end(), {w.x(), w.y(), w.z()});
        r.batch_n.insert(r.batch_n.end(), {m.x(), m.y(), m.z()});
        r.batch_c.insert(r.batch_c.end(), colour.begin(), colour.end());
      }
      for (const std::uint32_t i : unit.t) r.batch_t.push_back(base + i);
    };
    // The radius in pixels at a point, and the coarsest tessellation whose outline is within a
    // quarter pixel of a circle's there (n sides stray by r (1 - cos(pi / n))).
    const Eigen::Vector3f forward = (view.camera.target - view.camera.eye).normalized();
    const float focal = 0.5f * static_cast<float>(vp.height) / std::tan(0.5f * view.camera.fov_y_degrees * std::numbers::pi_v<float> / 180.0f);
    const auto detail = [&](const Eigen::Vector3f& at, float radius) {
      const float depth = (at - view.camera.eye).dot(forward);
      if (depth <= view.camera.near_plane) return 2;
      const float pixels = radius * focal / depth;
      return pixels < 1.8f ? 0 : pixels < 3.2f ? 1 : 2;
    };
    for (const TubeDraw& t : view.tubes) {
      const Eigen::Vector3f axis = t.b - t.a;
      const float len = axis.norm();
      if (len < 1e-7f) continue;
      const Eigen::Vector3f along = axis / len;
      const Eigen::Vector3f helper = std::abs(along.y()) < 0.99f ? Eigen::Vector3f::UnitY() : Eigen::Vector3f::UnitX();
      const Eigen::Vector3f across = helper.cross(along).normalized();
      const Eigen::Vector3f third = across.cross(along);
      Eigen::Matrix3f basis, normal_basis;
      basis << across * t.radius, along * len, third * t.radius;
      normal_basis << across, along, third;
      const int k = std::max(detail(t.a, t.radius), detail(t.b, t.radius));
      append(r.cylinders[k], basis, t.a, normal_basis, t.colour);
    }
    const auto tube_indices = static_cast<GLsizei>(r.batch_t.size());
    for (const SphereDraw& s : view.spheres) {
      append(r.spheres[detail(s.centre, s.radius)], Eigen::Matrix3f::Identity() * s.radius, s.centre, Eigen::Matrix3f::Identity(),
             s.colour);
    }
    const std::pair<const std::vector<float>*, GLuint> arrays[] = {
        {&r.batch_p, r.batch_buffers[0]}, {&r.batch_n, r.batch_buffers[1]}, {&r.batch_c, r.batch_buffers[2]}};
    for (const auto& [data, buffer] : arrays) {
      glBindBuffer(GL_ARRAY_BUFFER, buffer);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data->size() * sizeof(float)), data->data(), GL_STREAM_DRAW);
    }
    glBindVertexArray(r.batch_vao);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(r.batch_t.size() * sizeof(std::uint32_t)), r.batch_t.data(),
                 GL_STREAM_DRAW);
    r.lit.use();
    r.lit.set("u_model", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
    r.lit.set("u_normal_matrix", Eigen::Matrix3f(Eigen::Matrix3f::Identity()));
    r.lit.set("u_vertex_colour", 1);
    r.set_material(r.lit, Material::plastic);
    glDrawElements(GL_TRIANGLES, tube_indices, GL_UNSIGNED_INT, nullptr);  // open: both sides seen
    // Spheres are closed and wound outward: the rasterizer need not see their back halves.
    glEnable(GL_CULL_FACE);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.batch_t.size()) - tube_indices, GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(static_cast<std::uintptr_t>(tube_indices) * sizeof(std::uint32_t)));
    glDisable(GL_CULL_FACE);
    r.set_material(r.lit, Material::skin);
  }

  // Lines, all in one draw.
  if (!view.lines.empty()) {
    r.line_p.clear();
    r.line_c.clear();
    for (const LineDraw& l : view.lines) {
      r.line_p.insert(r.line_p.end(), {l.a.x(), l.a.y(), l.a.z(), l.b.x(), l.b.y(), l.b.z()});
      r.line_c.insert(r.line_c.end(), l.colour.begin(), l.colour.end());
      r.line_c.insert(r.line_c.end(), l.colour.begin(), l.colour.end());
    }
    const std::pair<const std::vector<float>*, GLuint> arrays[] = {{&r.line_p, r.line_buffers[0]}, {&r.line_c, r.line_buffers[1]}};
    for (const auto& [data, buffer] : arrays) {
      glBindBuffer(GL_ARRAY_BUFFER, buffer);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data->size() * sizeof(float)), data->data(), GL_STREAM_DRAW);
    }
    r.line.use();
    r.line.set("u_view_projection", view_projection);
    r.line.set("u_clip_plane", clip_plane);
    r.line.set("u_vertex_colour", 1);
    r.line.set("u_alpha", 1.0f);
    glBindVertexArray(r.line_vao);
    glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(2 * view.lines.size()));
    r.lit.use();
  }

  // Translucent skins: depth pre-pass, then only the nearest layer blends.
  bool any_translucent = false;
  for (const SkinDraw& s : view.skins) any_translucent |= s.opacity < 1.0f;
  if (any_translucent) {
    r.lit.use();
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    for (const SkinDraw& s : view.skins) {
      if (s.opacity >= 1.0f) continue;
      const GpuMesh& m = skin_mesh(s);
      glBindVertexArray(m.vao);
      glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
      glDepthFunc(GL_LESS);
      glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
      glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
      glDepthFunc(GL_LEQUAL);
      glDepthMask(GL_FALSE);
      glEnable(GL_BLEND);
      glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
      r.lit.set("u_opacity", s.opacity);
      glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
      glDisable(GL_BLEND);
      glDepthMask(GL_TRUE);
      glDepthFunc(GL_LESS);
      if (view.wireframe) wireframe(m);
    }
    glDisable(GL_CULL_FACE);
  }
  glBindVertexArray(0);
  glDisable(GL_CLIP_DISTANCE0);
  glDisable(GL_SCISSOR_TEST);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    throw std::runtime_error(fmt::format("renderer: OpenGL error 0x{:x} while drawing", e));
  }
}

void Renderer::present(unsigned framebuffer, int width, int height) {
  Impl& r = *impl_;
  r.composite_pending();
  glBindFramebuffer(GL_READ_FRAMEBUFFER, r.resolve_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer);
  glBlitFramebuffer(0, 0, r.width, r.height, 0, 0, width, height, GL_COLOR_BUFFER_BIT,
                    width == r.width && height == r.height ? GL_NEAREST : GL_LINEAR);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glViewport(0, 0, width, height);
}

void Renderer::read_pixels(std::span<std::uint8_t> rgba) {
  Impl& r = *impl_;
  const auto row_bytes = static_cast<std::size_t>(r.width) * 4;
  if (rgba.size() != row_bytes * static_cast<std::size_t>(r.height)) {
    throw std::invalid_argument("renderer: read_pixels wants width*height*4 bytes");
  }
  r.composite_pending();
  glBindFramebuffer(GL_READ_FRAMEBUFFER, r.resolve_fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  r.rows.resize(rgba.size());
  glReadPixels(0, 0, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, r.rows.data());
  for (int y = 0; y < r.height; ++y) {  // OpenGL's rows run bottom-up
    std::memcpy(rgba.data() + static_cast<std::size_t>(y) * row_bytes,
                r.rows.data() + static_cast<std::size_t>(r.height - 1 - y) * row_bytes, row_bytes);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    throw std::runtime_error(fmt::format("renderer: OpenGL error 0x{:x} while reading the picture", e));
  }
}

}  // namespace osimskin::render
