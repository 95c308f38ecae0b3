// The renderer's materials, each owning its shaders in its own file:
//   material_lit.cpp         lit surfaces (skin, bone, plastic): three-point lighting, sky/ground ambient
//   material_background.cpp  the sky, the floor and the contact-shadow decal on it
//   material_shadow.cpp      the occlusion map the contact shadow is blurred from
//   material_line.cpp        unlit lines (the wireframe, View::lines)
//   material_composite.cpp   the multisampled scene over the background
// Lighting is computed in linear light and written as sRGB (x^(1/2.2)), with no tone curve, so a
// colour handed in comes out as itself where it is fully lit from the front: the muscle colours
// of the legend are the colours on the skin. Needs a current OpenGL context.
#pragma once

#include "osimskin/render/camera.hpp"
#include "osimskin/render/gl_program.hpp"
#include "osimskin/render/renderer.hpp"

namespace osimskin::render::detail {

// Lit meshes: vertex colours or one colour (u_vertex_colour, u_colour), a model matrix, a clip
// plane, an opacity.
Program lit_program();
// The lights, which follow the camera so every view is lit alike.
void set_lights(const Program& lit, const Camera& camera);
void set_material(const Program& lit, Material material);

// The sky (6 * kSkyCells^2 vertices, no buffers), the floor and the shadow decal (4-vertex strips).
inline constexpr int kSkyCells = 16;
Program sky_program();
Program floor_program();
Program shadow_decal_program();

// The occlusion map of the contact shadow: kShadowSize^2 texels.
inline constexpr int kShadowSize = 160;  // ~3 cm texels over a 4.5 m region; blurred anyway
Program shadow_program();

// Unlit lines; the wireframe's colour and alpha.
inline constexpr float kWireframeAlpha = 0.35f;
inline constexpr Rgb kWireframeColour{0.16f, 0.12f, 0.11f};  // a dark warm brown: edges read over any muscle colour
Program line_program();

// The scene over the background, averaging `samples` samples a pixel.
Program composite_program(int samples);

}  // namespace osimskin::render::detail
