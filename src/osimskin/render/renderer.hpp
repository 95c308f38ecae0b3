// The scene renderer: OpenGL 3.3 core with shaders, drawing offscreen and reading the picture
// back, so it runs headless (gl_context.hpp) and inside the viewer's window. The background (sky,
// floor, shadow) is drawn at one sample a pixel, the scene multisampled over a clear background
// and composited over it where it covers anything. It knows nothing of OpenSim: callers hand it
// triangle meshes, tubes and spheres in ground coordinates (metres, Y up) and a camera per view.
//
// Per view: a sky gradient; a floor with a metre/decimetre grid that fades into the sky, and a
// soft contact shadow (the occluders are rendered from above into an occlusion map whose value
// decays with height above the floor, then blurred on the floor, so feet on the ground cast a
// dark, tight shadow and a swinging leg a faint, wide one); three-point lighting (key, fill,
// rim) and a sky/ground ambient; a skin material with wrapped diffuse and a warm terminator
// for the look of light scattered under skin, a broad faint specular; bone, tube and sphere
// materials. A translucent skin (opacity < 1) is drawn last over a depth pre-pass, so only its
// nearest layer blends over the bones. Optionally the skins' triangle edges (wireframe) and thin
// unlit lines (vertex normals, guides) on top.
//
// A view is drawn as a list of named passes (renderer_state.hpp kViewPasses, render_passes.cpp);
// each material owns its shaders (materials.hpp); the unit meshes are primitives.hpp's.
//
// Requires a current OpenGL context for its whole life (construct and destroy it on that thread).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "osimskin/render/camera.hpp"

namespace osimskin::render {

using Rgb = std::array<float, 3>;  // sRGB, 0..1

struct Viewport {
  int x = 0, y = 0, width = 0, height = 0;  // pixels, origin at the image's top left
};

enum class Material { skin, bone, plastic };

struct SkinDraw {
  int skin = -1;         // from Renderer::add_skin
  float opacity = 1.0f;  // < 1: translucent, over what is behind it
};
struct MeshDraw {
  int mesh = -1;                                        // from Renderer::add_mesh
  Eigen::Matrix4f model = Eigen::Matrix4f::Identity();  // mesh frame to ground (may scale)
  Rgb colour{0.89f, 0.86f, 0.77f};
  Material material = Material::bone;
  bool cast_shadow = true;  // false for the ground's own geometry (a treadmill, a floor)
};
struct TubeDraw {  // a cylinder from a to b
  Eigen::Vector3f a, b;
  float radius;
  Rgb colour;
};
struct SphereDraw {
  Eigen::Vector3f centre;
  float radius;
  Rgb colour;
};
struct LineDraw {  // a 1-pixel line from a to b, unlit, depth-tested
  Eigen::Vector3f a, b;
  Rgb colour;
};

struct View {
  Viewport viewport;
  Camera camera;
  std::vector<SkinDraw> skins;
  std::vector<MeshDraw> meshes;
  std::vector<TubeDraw> tubes;
  std::vector<SphereDraw> spheres;
  std::vector<LineDraw> lines;
  bool floor = true;
  // The skins' triangle edges as dark lines over their shaded surface.
  bool wireframe = false;
  float floor_height = 0.0f;
  // Where the contact shadow is computed (its x/z extent); empty = 3 m around the camera target.
  Eigen::AlignedBox3f shadow_region;
  void clear() {
    skins.clear();
    meshes.clear();
    tubes.clear();
    spheres.clear();
    lines.clear();
  }
};

class Renderer {
 public:
  // samples: multisample antialiasing (clamped to what the driver offers; 1 = none).
  Renderer(int width, int height, int samples = 4);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  int samples() const;

  // A static triangle mesh (bones): positions and normals V x 3 (row-major floats), triangles
  // F x 3. Normals may be empty: then they are computed, area-weighted.
  int add_mesh(std::span<const float> positions, std::span<const float> normals,
               std::span<const std::uint32_t> triangles);
  // A deforming skin: fixed triangles over vertex_count vertices; update_skin replaces its
  // positions, normals and colours (each vertex_count x 3) for the next draws.
  int add_skin(std::span<const std::uint32_t> triangles, std::size_t vertex_count);
  void update_skin(int skin, std::span<const float> positions, std::span<const float> normals,
                   std::span<const float> colours);

  // Starts a picture: clears the whole image to `background`.
  void begin_frame(const Rgb& background = {1.0f, 1.0f, 1.0f});
  void draw(const View& view);
  // Resolves the multisampled image and copies it out, RGBA8, row 0 at the top (width*height*4 bytes).
  void read_pixels(std::span<std::uint8_t> rgba);
  // Resolves the picture into another framebuffer (0: a window's), scaled to width x height, for
  // a window to show it. Leaves that framebuffer bound for drawing (a GUI on top).
  void present(unsigned framebuffer, int width, int height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace osimskin::render
