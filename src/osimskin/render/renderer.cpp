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

#include "osimskin/geometry/vertex_normals.hpp"
#include "osimskin/render/materials.hpp"
#include "osimskin/render/primitives.hpp"
#include "osimskin/render/renderer_state.hpp"

namespace osimskin::render {

namespace detail {

void delete_mesh(GpuMesh& m) {
  const GLuint buffers[] = {m.positions, m.normals, m.colours, m.indices, m.shadow_indices};
  glDeleteBuffers(5, buffers);
  glDeleteVertexArrays(1, &m.vao);
  glDeleteVertexArrays(1, &m.shadow_vao);
  m = GpuMesh{};
}

GpuMesh RendererState::upload(std::span<const float> p, std::span<const float> n, std::span<const std::uint32_t> t_in,
                              bool dynamic) {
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
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.size() * sizeof(float)), p.empty() ? nullptr : p.data(),
               usage);
  attribute(m.positions, 0, 3);
  glGenBuffers(1, &m.normals);
  glBindBuffer(GL_ARRAY_BUFFER, m.normals);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n.size() * sizeof(float)), n.empty() ? nullptr : n.data(),
               usage);
  attribute(m.normals, 1, 3);
  if (dynamic) {
    glGenBuffers(1, &m.colours);
    glBindBuffer(GL_ARRAY_BUFFER, m.colours);
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(p.size() * sizeof(float)), nullptr, usage);
    attribute(m.colours, 2, 3);
  }
  glGenBuffers(1, &m.indices);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.indices);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(t.size() * sizeof(std::uint32_t)), t.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
  for (std::size_t v = 0; v + 2 < p.size(); v += 3) m.bounds.extend(Eigen::Vector3f(p[v], p[v + 1], p[v + 2]));
  // The occlusion map is coarse and blurred, so an eighth of the triangles draws the same shadow. The
  // simplified triangles index the same vertices, so a deforming skin's updates serve both;
  // a skin has no positions yet, so it is simplified in its first pose.
  if (dynamic) m.pending_triangles = std::move(t);
  else set_shadow_indices(m, p, t);
  return m;
}

void RendererState::set_shadow_indices(GpuMesh& m, std::span<const float> p, std::span<const std::uint32_t> t) {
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
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(simple.size() * sizeof(std::uint32_t)), simple.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
  m.shadow_index_count = static_cast<GLsizei>(simple.size());
}

void RendererState::add_pending(Rect a) {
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

void RendererState::composite_pending() {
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

}  // namespace detail

using namespace detail;

struct Renderer::Impl : RendererState {};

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
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, width, height, 0, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT,
                 nullptr);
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

  r.lit = lit_program();
  r.floor = floor_program();
  r.shadow_decal = shadow_decal_program();
  r.sky = sky_program();
  r.shadow = shadow_program();
  r.line = line_program();
  r.composite = composite_program(r.samples);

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

int Renderer::add_mesh(std::span<const float> positions, std::span<const float> normals,
                       std::span<const std::uint32_t> triangles) {
  if (positions.size() % 3 != 0 || triangles.size() % 3 != 0 ||
      (!normals.empty() && normals.size() != positions.size())) {
    throw std::invalid_argument("renderer: add_mesh wants V x 3 positions (and normals) and F x 3 triangles");
  }
  const std::size_t v = positions.size() / 3;
  for (const std::uint32_t i : triangles) {
    if (i >= v) throw std::invalid_argument("renderer: add_mesh: a triangle refers to a vertex past the end");
  }
  std::vector<float> computed;
  if (normals.empty()) {
    computed.resize(positions.size());
    geometry::vertex_normals(positions, triangles, computed);
    normals = computed;
  }
  impl_->meshes.push_back(impl_->upload(positions, normals, triangles, false));
  return static_cast<int>(impl_->meshes.size() - 1);
}

int Renderer::add_skin(std::span<const std::uint32_t> triangles, std::size_t vertex_count) {
  for (const std::uint32_t i : triangles) {
    if (i >= vertex_count)
      throw std::invalid_argument("renderer: add_skin: a triangle refers to a vertex past the end");
  }
  const std::vector<float> zeros(vertex_count * 3, 0.0f);
  impl_->skins.push_back(impl_->upload(zeros, zeros, triangles, true));
  return static_cast<int>(impl_->skins.size() - 1);
}

void Renderer::update_skin(int skin, std::span<const float> positions, std::span<const float> normals,
                           std::span<const float> colours) {
  if (skin < 0 || static_cast<std::size_t>(skin) >= impl_->skins.size())
    throw std::invalid_argument("renderer: no such skin");
  GpuMesh& m = impl_->skins[static_cast<std::size_t>(skin)];
  const std::size_t n = m.vertex_count * 3;
  if (positions.size() != n || normals.size() != n || colours.size() != n) {
    throw std::invalid_argument(
        fmt::format("renderer: update_skin wants {} floats in each of positions, normals, colours", n));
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
  for (std::size_t v = 0; v + 2 < n; v += 3)
    m.bounds.extend(Eigen::Vector3f(positions[v], positions[v + 1], positions[v + 2]));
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
    for (const RendererState::Rect& a : r.dirty) {
      glScissor(a[0], a[1], a[2], a[3]);
      glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    }
    glDisable(GL_SCISSOR_TEST);
  }
  r.dirty.clear();
  r.drawn.clear();
  r.pending.clear();
}

// A view is the list of passes in renderer_state.hpp, run in order.
void Renderer::draw(const View& view) {
  Impl& r = *impl_;
  const Viewport& vp = view.viewport;
  if (vp.width <= 0 || vp.height <= 0) return;
  const float aspect = static_cast<float>(vp.width) / static_cast<float>(vp.height);
  ViewPass pass(view, projection_matrix(view.camera, aspect) * view_matrix(view.camera));
  for (const Pass& p : kViewPasses) p.run(r, pass);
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
