#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <fmt/format.h>

#include "osimskin/render/materials.hpp"
#include "osimskin/render/primitives.hpp"
#include "osimskin/render/renderer_state.hpp"

namespace osimskin::render::detail {

namespace {

// Wireframe: the skin's front-facing edges again as lines, pulled towards the eye so they win
// the depth test against their own surface, blended so the colours still show through.
void draw_wireframe(RendererState& r, const ViewPass& pass, const GpuMesh& m) {
  const Eigen::Matrix4f& view_projection = pass.view_projection;
  const Eigen::Vector4f& clip_plane = pass.clip_plane;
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
}

}  // namespace

void contact_shadow_pass(RendererState& r, ViewPass& pass) {
  pass.floor_seen = pass.view.floor && pass.view.camera.eye.y() > pass.view.floor_height;
  const View& view = pass.view;
  const bool floor_seen = pass.floor_seen;
  Eigen::Vector4f& shadow_rect = pass.shadow_rect;
  Eigen::AlignedBox2f& shadowed = pass.shadowed;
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
      const GpuMesh& m = r.skin_mesh(s);
      if (m.shadow_vao == 0) continue;  // never posed
      occluders.extend(m.bounds);
      glBindVertexArray(m.shadow_vao);
      glDrawElements(GL_TRIANGLES, m.shadow_index_count, GL_UNSIGNED_INT, nullptr);
    }
    if (view.skins.empty()) {  // bones inside a skin would darken nothing the skin does not
      for (const MeshDraw& d : view.meshes) {
        if (!d.cast_shadow) continue;
        const GpuMesh& m = r.static_mesh(d);
        for (int k = 0; k < 8; ++k) {
          occluders.extend(
              (d.model * m.bounds.corner(static_cast<Eigen::AlignedBox3f::CornerType>(k)).homogeneous()).head<3>());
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
      shadowed = Eigen::AlignedBox2f(lo - reach, hi + reach)
                     .intersection(Eigen::AlignedBox2f(Eigen::Vector2f(x0, z0), Eigen::Vector2f(x1, z1)));
    }
  }
}

void background_pass(RendererState& r, ViewPass& pass) {
  const View& view = pass.view;
  const Viewport& vp = view.viewport;
  const Eigen::Matrix4f& view_projection = pass.view_projection;
  const bool floor_seen = pass.floor_seen;
  Eigen::Vector4f& shadow_rect = pass.shadow_rect;
  Eigen::AlignedBox2f& shadowed = pass.shadowed;
  // 2. The background, in the view's viewport (origin at the image's top left) of the final image.
  pass.viewport = {vp.x, r.height - vp.y - vp.height, vp.width, vp.height};
  const RendererState::Rect& viewport = pass.viewport;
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
      r.shadow_decal.set(
          "u_rect", Eigen::Vector4f(shadowed.min().x(), shadowed.min().y(), shadowed.max().x(), shadowed.max().y()));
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
}

void scene_setup_pass(RendererState& r, ViewPass& pass) {
  const View& view = pass.view;
  const Eigen::Matrix4f& view_projection = pass.view_projection;
  const bool floor_seen = pass.floor_seen;
  const RendererState::Rect& viewport = pass.viewport;
  // 3. The scene, multisampled, over a clear background. begin_frame cleared it; a view over an
  // earlier one replaces what that drew here.
  glBindFramebuffer(GL_FRAMEBUFFER, r.msaa_fbo);
  if (std::any_of(r.drawn.begin(), r.drawn.end(), [&](const RendererState::Rect& d) { return overlap(d, viewport); })) {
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
  for (const SkinDraw& s : view.skins) cover(r.skin_mesh(s).bounds, identity);
  for (const MeshDraw& d : view.meshes) cover(r.static_mesh(d).bounds, d.model);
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
    RendererState::Rect rect = viewport;
    if (!covers_all) {
      // Two pixels of margin: lines are a pixel wide and samples lie anywhere in their pixel.
      const auto px = [](float ndc, int origin, int size) {
        return static_cast<float>(origin) + (0.5f * ndc + 0.5f) * static_cast<float>(size);
      };
      const float fx0 = std::floor(px(covered.min().x(), viewport[0], viewport[2])) - 2.0f;
      const float fy0 = std::floor(px(covered.min().y(), viewport[1], viewport[3])) - 2.0f;
      const float fx1 = std::ceil(px(covered.max().x(), viewport[0], viewport[2])) + 2.0f;
      const float fy1 = std::ceil(px(covered.max().y(), viewport[1], viewport[3])) + 2.0f;
      // Clamped in floats first: a part far off screen projects to huge coordinates.
      const auto clamp = [](float v, int lo, int hi) {
        return static_cast<int>(std::clamp(v, static_cast<float>(lo), static_cast<float>(hi)));
      };
      const int x0 = clamp(fx0, viewport[0], viewport[0] + viewport[2]),
                x1 = clamp(fx1, viewport[0], viewport[0] + viewport[2]);
      const int y0 = clamp(fy0, viewport[1], viewport[1] + viewport[3]),
                y1 = clamp(fy1, viewport[1], viewport[1] + viewport[3]);
      rect = {x0, y0, x1 - x0, y1 - y0};
    }
    if (rect[2] > 0 && rect[3] > 0) {
      r.add_pending(rect);
      r.dirty.push_back(rect);
    }
  }
  // The floor hides what is under it: a clip plane at its height does what its depth would.
  pass.clip_plane = floor_seen ? Eigen::Vector4f(0.0f, 1.0f, 0.0f, -view.floor_height) : Eigen::Vector4f(0, 0, 0, 1);
  glEnable(GL_CLIP_DISTANCE0);
}

void opaque_pass(RendererState& r, ViewPass& pass) {
  const View& view = pass.view;
  const Eigen::Matrix4f& view_projection = pass.view_projection;
  const Eigen::Vector4f& clip_plane = pass.clip_plane;
  // Opaque: bone meshes, tubes, spheres, opaque skins.
  r.lit.use();
  r.lit.set("u_view_projection", view_projection);
  r.lit.set("u_clip_plane", clip_plane);
  set_lights(r.lit, view.camera);
  r.lit.set("u_opacity", 1.0f);
  r.lit.set("u_vertex_colour", 0);
  for (const MeshDraw& d : view.meshes) {
    const GpuMesh& m = r.static_mesh(d);
    set_material(r.lit, d.material);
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
  set_material(r.lit, Material::skin);
  // A skin is closed and wound outward: its back faces are hidden, and culling them halves the
  // triangles the (software) rasterizer sees.
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glFrontFace(GL_CCW);
  for (const SkinDraw& s : view.skins) {
    if (s.opacity < 1.0f) continue;
    const GpuMesh& m = r.skin_mesh(s);
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
    if (view.wireframe) draw_wireframe(r, pass, m);
  }
  glDisable(GL_CULL_FACE);
}

void tube_sphere_pass(RendererState& r, ViewPass& pass) {
  const View& view = pass.view;
  const Viewport& vp = view.viewport;
  if (!view.tubes.empty() || !view.spheres.empty()) {
    r.batch_p.clear();
    r.batch_n.clear();
    r.batch_c.clear();
    r.batch_t.clear();
    const auto append = [&](const RendererState::UnitMesh& unit, const Eigen::Matrix3f& basis,
                            const Eigen::Vector3f& origin, const Eigen::Matrix3f& normal_basis, const Rgb& colour) {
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
    const float focal = 0.5f * static_cast<float>(vp.height) /
                        std::tan(0.5f * view.camera.fov_y_degrees * std::numbers::pi_v<float> / 180.0f);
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
      append(r.spheres[detail(s.centre, s.radius)], Eigen::Matrix3f::Identity() * s.radius, s.centre,
             Eigen::Matrix3f::Identity(), s.colour);
    }
    const std::pair<const std::vector<float>*, GLuint> arrays[] = {
        {&r.batch_p, r.batch_buffers[0]}, {&r.batch_n, r.batch_buffers[1]}, {&r.batch_c, r.batch_buffers[2]}};
    for (const auto& [data, buffer] : arrays) {
      glBindBuffer(GL_ARRAY_BUFFER, buffer);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data->size() * sizeof(float)), data->data(),
                   GL_STREAM_DRAW);
    }
    glBindVertexArray(r.batch_vao);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(r.batch_t.size() * sizeof(std::uint32_t)),
                 r.batch_t.data(), GL_STREAM_DRAW);
    r.lit.use();
    r.lit.set("u_model", Eigen::Matrix4f(Eigen::Matrix4f::Identity()));
    r.lit.set("u_normal_matrix", Eigen::Matrix3f(Eigen::Matrix3f::Identity()));
    r.lit.set("u_vertex_colour", 1);
    set_material(r.lit, Material::plastic);
    glDrawElements(GL_TRIANGLES, tube_indices, GL_UNSIGNED_INT, nullptr);  // open: both sides seen
    // Spheres are closed and wound outward: the rasterizer need not see their back halves.
    glEnable(GL_CULL_FACE);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(r.batch_t.size()) - tube_indices, GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(static_cast<std::uintptr_t>(tube_indices) * sizeof(std::uint32_t)));
    glDisable(GL_CULL_FACE);
    set_material(r.lit, Material::skin);
  }
}

void line_pass(RendererState& r, ViewPass& pass) {
  const View& view = pass.view;
  const Eigen::Matrix4f& view_projection = pass.view_projection;
  const Eigen::Vector4f& clip_plane = pass.clip_plane;
  // Lines, all in one draw.
  if (!view.lines.empty()) {
    r.line_p.clear();
    r.line_c.clear();
    for (const LineDraw& l : view.lines) {
      r.line_p.insert(r.line_p.end(), {l.a.x(), l.a.y(), l.a.z(), l.b.x(), l.b.y(), l.b.z()});
      r.line_c.insert(r.line_c.end(), l.colour.begin(), l.colour.end());
      r.line_c.insert(r.line_c.end(), l.colour.begin(), l.colour.end());
    }
    const std::pair<const std::vector<float>*, GLuint> arrays[] = {{&r.line_p, r.line_buffers[0]},
                                                                   {&r.line_c, r.line_buffers[1]}};
    for (const auto& [data, buffer] : arrays) {
      glBindBuffer(GL_ARRAY_BUFFER, buffer);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data->size() * sizeof(float)), data->data(),
                   GL_STREAM_DRAW);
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
}

void translucent_pass(RendererState& r, ViewPass& pass) {
  const View& view = pass.view;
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
      const GpuMesh& m = r.skin_mesh(s);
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
      if (view.wireframe) draw_wireframe(r, pass, m);
    }
    glDisable(GL_CULL_FACE);
  }
}

void finish_pass(RendererState& /*r*/, ViewPass& /*c*/) {
  glBindVertexArray(0);
  glDisable(GL_CLIP_DISTANCE0);
  glDisable(GL_SCISSOR_TEST);
  if (const GLenum e = glGetError(); e != GL_NO_ERROR) {
    throw std::runtime_error(fmt::format("renderer: OpenGL error 0x{:x} while drawing", e));
  }
}

}  // namespace osimskin::render::detail
