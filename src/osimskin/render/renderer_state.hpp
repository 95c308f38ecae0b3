// The renderer's state and its passes (renderer.hpp), shared by renderer.cpp (resources, frames,
// read-back) and render_passes.cpp (what Renderer::draw does for a view). Needs a current OpenGL
// context.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include <epoxy/gl.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/render/gl_program.hpp"
#include "osimskin/render/renderer.hpp"

namespace osimskin::render::detail {

struct GpuMesh {
  GLuint vao = 0, positions = 0, normals = 0, colours = 0, indices = 0;
  GLuint shadow_vao = 0, shadow_indices = 0;  // a simplified triangle set for the occlusion map
  GLsizei index_count = 0, shadow_index_count = 0;
  std::size_t vertex_count = 0;
  Eigen::AlignedBox3f bounds;
  std::vector<std::uint32_t> pending_triangles;  // a skin's, until its first pose simplifies them
};

void delete_mesh(GpuMesh& m);

inline bool overlap(const std::array<int, 4>& a, const std::array<int, 4>& b) {  // x, y, width, height
  return a[0] < b[0] + b[2] && b[0] < a[0] + a[2] && a[1] < b[1] + b[3] && b[1] < a[1] + a[3];
}

struct RendererState {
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
  UnitMesh cylinders[3], spheres[3];             // 6, 8, 10 sides; 6x4, 8x6, 12x8
  std::vector<float> batch_p, batch_n, batch_c;  // reused per view
  std::vector<std::uint32_t> batch_t;
  GLuint batch_vao = 0, batch_buffers[4] = {0, 0, 0, 0};
  std::vector<float> line_p, line_c;  // View::lines, batched the same way (one draw per view)
  GLuint line_vao = 0, line_buffers[2] = {0, 0};
  std::vector<std::uint8_t> rows;  // readback, bottom-up

  Rgb sky_top{0.93f, 0.945f, 0.96f};
  Rgb horizon{0.80f, 0.815f, 0.83f};
  Rgb floor_colour{0.86f, 0.86f, 0.85f};

  GpuMesh upload(std::span<const float> p, std::span<const float> n, std::span<const std::uint32_t> t_in, bool dynamic);
  void set_shadow_indices(GpuMesh& m, std::span<const float> p, std::span<const std::uint32_t> t);
  // Pending rectangles are kept disjoint (overlapping ones merged), so that no pixel is
  // composited twice.
  void add_pending(Rect a);
  // The scene over the background in the final image, where it covers anything.
  void composite_pending();

  const GpuMesh& skin_mesh(const SkinDraw& s) const {
    if (s.skin < 0 || static_cast<std::size_t>(s.skin) >= skins.size())
      throw std::invalid_argument("renderer: no such skin");
    return skins[static_cast<std::size_t>(s.skin)];
  }
  const GpuMesh& static_mesh(const MeshDraw& m) const {
    if (m.mesh < 0 || static_cast<std::size_t>(m.mesh) >= meshes.size())
      throw std::invalid_argument("renderer: no such mesh");
    return meshes[static_cast<std::size_t>(m.mesh)];
  }
};

// What the passes of one view hand on to the next.
struct ViewPass {
  ViewPass(const View& v, const Eigen::Matrix4f& vp) : view(v), view_projection(vp) {}
  const View& view;
  Eigen::Matrix4f view_projection;
  bool floor_seen = false;                   // the floor is drawn (the eye above it)
  Eigen::Vector4f shadow_rect{0, 0, 1, 1};   // the occlusion map's x0, z0, 1/width, 1/depth
  Eigen::AlignedBox2f shadowed;              // x, z: where the map is not clear, blur included
  RendererState::Rect viewport{0, 0, 0, 0};  // OpenGL's pixels
  Eigen::Vector4f clip_plane{0, 0, 0, 1};    // what is under the floor is hidden
};

// A view is drawn as these passes, in this order (render_passes.cpp).
using PassFunction = void (*)(RendererState&, ViewPass&);
struct Pass {
  const char* name;
  PassFunction run;
};
void contact_shadow_pass(RendererState& r, ViewPass& pass);  // occluders from above into the occlusion map
void background_pass(RendererState& r, ViewPass& pass);      // sky, floor, the shadow on it: final image, one sample
void scene_setup_pass(RendererState& r, ViewPass& pass);     // the multisampled scene's clear, coverage, clip plane
void opaque_pass(RendererState& r, ViewPass& pass);          // bone meshes and opaque skins (their wireframe)
void tube_sphere_pass(RendererState& r, ViewPass& pass);     // muscle lines, markers, joints: one batch
void line_pass(RendererState& r, ViewPass& pass);            // View::lines, unlit
void translucent_pass(RendererState& r, ViewPass& pass);     // translucent skins over a depth pre-pass
void finish_pass(RendererState& r, ViewPass& pass);          // state back, errors reported
inline constexpr Pass kViewPasses[] = {{"contact shadow", contact_shadow_pass}, {"background", background_pass},
                                       {"scene setup", scene_setup_pass},       {"opaque", opaque_pass},
                                       {"tubes and spheres", tube_sphere_pass}, {"lines", line_pass},
                                       {"translucent", translucent_pass},       {"finish", finish_pass}};

}  // namespace osimskin::render::detail
