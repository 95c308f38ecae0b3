// The renderer on Mesa's software rasterizer (headless EGL): what lands in the picture, checked
// against the geometry's own projection, not against stored images.
#include "osimskin/render/renderer.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "osimskin/fit/fit.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/render/gl_context.hpp"
#include "osimskin/render/image_writer.hpp"
#include "support/gait2392_walk.hpp"
#include "support/test_data.hpp"

namespace osimskin::render {
namespace {

constexpr int kW = 480, kH = 360;

struct Mask {
  std::vector<bool> on;
  int count = 0;
  int x0 = kW, y0 = kH, x1 = -1, y1 = -1;
};

template <typename Pred>
Mask mask_of(const std::vector<std::uint8_t>& rgba, Pred pred) {
  Mask m;
  m.on.assign(kW * kH, false);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * kW + x) * 4];
      if (pred(p[0], p[1], p[2])) {
        m.on[y * kW + x] = true;
        ++m.count;
        m.x0 = std::min(m.x0, x);
        m.y0 = std::min(m.y0, y);
        m.x1 = std::max(m.x1, x);
        m.y1 = std::max(m.y1, y);
      }
    }
  }
  return m;
}

// Pixel position of a point, image row 0 at the top.
Eigen::Vector2f to_pixel(const Camera& c, const Eigen::Vector3f& p) {
  const Eigen::Vector4f clip = projection_matrix(c, static_cast<float>(kW) / kH) * view_matrix(c) * p.homogeneous();
  const Eigen::Vector2f ndc = clip.head<2>() / clip.w();
  return {(ndc.x() + 1.0f) * 0.5f * kW, (1.0f - ndc.y()) * 0.5f * kH};
}

bool greenish(int r, int g, int b) { return g > r + 40 && g > b + 40; }

const test::FittedWalk& gait2392() { return test::fitted_gait2392_walk(); }

std::span<const std::uint32_t> triangles_of(const fit::FittedBody& body) {
  return {reinterpret_cast<const std::uint32_t*>(body.triangles.data()),
          static_cast<std::size_t>(body.triangles.size())};
}

TEST(Renderer, HeadlessContextIsOpenGL33OrNewer) {
  const auto gl = GlContext::create_headless();
  EXPECT_FALSE(gl->renderer().empty());
  EXPECT_GE(gl->version().substr(0, 3), std::string("3.3"));
}

TEST(Renderer, ACubeCoversItsProjectedSquare) {
  const auto gl = GlContext::create_headless();
  Renderer r(kW, kH, 4);
  // A cube of side 0.5 m centred 1 m above the floor, seen straight from the front (+X).
  std::vector<float> p;
  for (int i = 0; i < 8; ++i)
    p.insert(p.end(), {0.25f * ((i & 1) ? 1 : -1), 1.0f + 0.25f * ((i & 2) ? 1 : -1), 0.25f * ((i & 4) ? 1 : -1)});
  const std::vector<std::uint32_t> t = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                        2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  const int skin = r.add_skin(t, 8);
  std::vector<float> n(24, 0.0f), c(24);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3f d = Eigen::Vector3f(p[3 * i], p[3 * i + 1] - 1.0f, p[3 * i + 2]).normalized();
    n[3 * i] = d.x(), n[3 * i + 1] = d.y(), n[3 * i + 2] = d.z();
    c[3 * i] = 0.1f, c[3 * i + 1] = 0.9f, c[3 * i + 2] = 0.1f;
  }
  r.update_skin(skin, p, n, c);
  View v;
  v.viewport = {0, 0, kW, kH};
  v.camera.eye = {4, 1, 0};
  v.camera.target = {0, 1, 0};
  v.floor = false;
  v.skins.push_back({skin, 1.0f});
  r.begin_frame();
  r.draw(v);
  std::vector<std::uint8_t> rgba(kW * kH * 4);
  r.read_pixels(rgba);
  const Mask m = mask_of(rgba, greenish);
  // The front face spans from 3.75 m away; its corners project to a square.
  const Eigen::Vector2f a = to_pixel(v.camera, {0.25f, 0.75f, -0.25f}), b = to_pixel(v.camera, {0.25f, 1.25f, 0.25f});
  const float expected = std::abs((b - a).x() * (b - a).y());
  EXPECT_NEAR(m.count, expected, 0.04 * expected);
  EXPECT_NEAR(m.x0, std::min(a.x(), b.x()), 1.5);
  EXPECT_NEAR(m.x1 + 1, std::max(a.x(), b.x()), 1.5);
  EXPECT_NEAR(m.y0, std::min(a.y(), b.y()), 1.5);
  EXPECT_NEAR(m.y1 + 1, std::max(a.y(), b.y()), 1.5);
}

// Regression (render aborted in mesh simplification): a bone mesh with no triangles, as OpenSim's
// own Geometry/axes.vtp, line.vtp and outline.vtp are, draws nothing and does not abort.
TEST(Renderer, ABoneMeshWithNoTrianglesDrawsNothing) {
  const auto gl = GlContext::create_headless();
  Renderer r(kW, kH, 1);
  const std::vector<float> p = {0.0f, 1.0f, 0.0f, 0.0f, 1.5f, 0.0f};
  MeshDraw d;
  d.mesh = r.add_mesh(p, {}, {});
  View v;
  v.viewport = {0, 0, kW, kH};
  v.camera.eye = {4, 1, 0};
  v.camera.target = {0, 1, 0};
  v.floor = false;
  std::vector<std::uint8_t> without(kW * kH * 4), with(kW * kH * 4);
  r.begin_frame();
  r.draw(v);
  r.read_pixels(without);
  v.meshes.push_back(d);
  r.begin_frame();
  r.draw(v);
  r.read_pixels(with);
  EXPECT_EQ(with, without);  // the same picture as with no mesh at all
}

TEST(Renderer, TheSkinCoversTheFrameWhereItsVerticesProject) {
  const test::FittedWalk& g = gait2392();
  const auto gl = GlContext::create_headless();
  Renderer r(kW, kH, 4);
  frames::FrameOptions options;
  options.colours.skin = {0.2f, 0.85f, 0.2f};  // green: easy to tell from sky and floor
  frames::FrameSource animation(g.model, g.body, g.motion, nullptr, {0.8}, options);
  frames::Frame f;
  animation.evaluate(0, f);
  const int skin = r.add_skin(triangles_of(g.body), g.body.vertex_count());
  r.update_skin(skin, f.positions, f.normals, f.colours);
  Eigen::AlignedBox3f box;
  for (std::size_t k = 0; k < f.positions.size(); k += 3)
    box.extend(Eigen::Vector3f(f.positions[k], f.positions[k + 1], f.positions[k + 2]));
  View v;
  v.viewport = {0, 0, kW, kH};
  v.camera = frame_subject(parse_camera_spec("side"), box, static_cast<float>(kW) / kH);
  v.floor_height = box.min().y();
  v.skins.push_back({skin, 1.0f});
  r.begin_frame();
  r.draw(v);
  std::vector<std::uint8_t> rgba(kW * kH * 4);
  r.read_pixels(rgba);
  const Mask m = mask_of(rgba, greenish);
  float x0 = 1e9f, x1 = -1e9f, y0 = 1e9f, y1 = -1e9f;
  for (std::size_t k = 0; k < f.positions.size(); k += 3) {
    const Eigen::Vector2f px = to_pixel(v.camera, {f.positions[k], f.positions[k + 1], f.positions[k + 2]});
    x0 = std::min(x0, px.x()), x1 = std::max(x1, px.x()), y0 = std::min(y0, px.y()), y1 = std::max(y1, px.y());
  }
  // The silhouette's extent is the vertices' projected extent, to a pixel or two of shading at
  // grazing edges; a body fills a good part of a well-framed picture.
  EXPECT_NEAR(m.x0, x0, 2.5);
  EXPECT_NEAR(m.x1 + 1, x1, 2.5);
  EXPECT_NEAR(m.y0, y0, 2.5);
  EXPECT_NEAR(m.y1 + 1, y1, 2.5);
  EXPECT_GT(y1 - y0, 0.7f * kH);
  EXPECT_GT(m.count, 0.04 * kW * kH);
}

TEST(Renderer, FullActivationReddensItsAreaAndZeroLeavesTheSkin) {
  const test::FittedWalk& g = gait2392();
  const auto gl = GlContext::create_headless();
  Renderer r(kW, kH, 4);
  const int skin = r.add_skin(triangles_of(g.body), g.body.vertex_count());
  // Synthetic activations: the right soleus fully on (or off), every other muscle off.
  muscle::Activations act;
  act.time = {0.0, 10.0};
  act.values = Eigen::MatrixXd::Zero(2, static_cast<Eigen::Index>(g.model.muscles.size()));
  act.column_of.assign(g.model.muscles.size(), 0);
  std::size_t soleus = 0;
  while (g.model.muscles[soleus].name != "soleus_r") ++soleus;
  frames::FrameOptions options;
  options.intensity.scale = muscle::IntensityScale::activation;  // full activation = full colour
  const auto render = [&](double a, frames::Frame& f) {
    act.values.col(static_cast<Eigen::Index>(soleus)).setConstant(a);
    frames::FrameSource animation(g.model, g.body, g.motion, &act, {1.3}, options);
    animation.evaluate(0, f);
    r.update_skin(skin, f.positions, f.normals, f.colours);
    Eigen::AlignedBox3f box;
    for (std::size_t k = 0; k < f.positions.size(); k += 3)
      box.extend(Eigen::Vector3f(f.positions[k], f.positions[k + 1], f.positions[k + 2]));
    View v;
    v.viewport = {0, 0, kW, kH};
    v.camera =
        frame_subject(parse_camera_spec("-150,5"), box, static_cast<float>(kW) / kH);  // from behind right: the calf
    v.floor_height = box.min().y();
    v.skins.push_back({skin, 1.0f});
    r.begin_frame();
    r.draw(v);
    std::vector<std::uint8_t> rgba(kW * kH * 4);
    r.read_pixels(rgba);
    return std::pair{rgba, v.camera};
  };
  frames::Frame off_frame, on_frame;
  const auto [off, camera] = render(0.0, off_frame);
  const auto [on, unused] = render(1.0, on_frame);
  // Without activations at all, the picture is the zero-activation picture, bit for bit.
  {
    frames::FrameSource plain(g.model, g.body, g.motion, nullptr, {1.3}, options);
    frames::Frame f;
    plain.evaluate(0, f);
    EXPECT_EQ(f.colours, off_frame.colours);
  }
  // Where the soleus area projects: colour is interpolated across every triangle with a corner in
  // the area, so the box spans those triangles' vertices (plus antialiasing's pixel or two).
  std::vector<bool> reached(g.body.vertex_count(), false);
  for (Eigen::Index f = 0; f < g.body.triangles.rows(); ++f) {
    const auto& t = g.body.triangles.row(f);
    if (on_frame.intensity[t(0)] > 0.0f || on_frame.intensity[t(1)] > 0.0f || on_frame.intensity[t(2)] > 0.0f) {
      for (int k = 0; k < 3; ++k) reached[static_cast<std::size_t>(t(k))] = true;
    }
  }
  float x0 = 1e9f, x1 = -1e9f, y0 = 1e9f, y1 = -1e9f;
  for (std::size_t v = 0; v < g.body.vertex_count(); ++v) {
    if (!reached[v]) continue;
    const Eigen::Vector2f px =
        to_pixel(camera, {on_frame.positions[3 * v], on_frame.positions[3 * v + 1], on_frame.positions[3 * v + 2]});
    x0 = std::min(x0, px.x()), x1 = std::max(x1, px.x()), y0 = std::min(y0, px.y()), y1 = std::max(y1, px.y());
  }
  ASSERT_LT(x0, x1);
  int changed = 0, changed_outside = 0, red = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * kW + x) * 4;
      int diff = 0;
      for (int c = 0; c < 3; ++c) diff = std::max(diff, std::abs(int(on[i + c]) - int(off[i + c])));
      if (diff <= 3) continue;
      ++changed;
      const bool inside = x >= x0 - 2 && x <= x1 + 2 && y >= y0 - 2 && y <= y1 + 2;
      if (!inside) ++changed_outside;
      // Full activation is the map's dark red end: red well above green and blue.
      if (on[i] > on[i + 1] + 60 && on[i] > on[i + 2] + 60) ++red;
    }
  }
  EXPECT_GT(changed, 300);
  EXPECT_EQ(changed_outside, 0);
  EXPECT_GT(red, changed / 2);
}

TEST(Renderer, SkeletonAndSkinSilhouettesLineUp) {
  const test::FittedWalk& g = gait2392();
  const auto gl = GlContext::create_headless();
  Renderer r(kW, kH, 1);
  frames::FrameOptions options;
  options.colours.skin = {0.2f, 0.85f, 0.2f};
  frames::FrameSource animation(g.model, g.body, g.motion, nullptr, {0.8}, options);
  frames::Frame f;
  animation.evaluate(0, f);
  const int skin = r.add_skin(triangles_of(g.body), g.body.vertex_count());
  r.update_skin(skin, f.positions, f.normals, f.colours);
  const osim::BoneMeshes bones = osim::load_bone_meshes(g.model, g.model_file.parent_path(), {}, test::data_dir());
  Eigen::AlignedBox3f box;
  for (std::size_t k = 0; k < f.positions.size(); k += 3)
    box.extend(Eigen::Vector3f(f.positions[k], f.positions[k + 1], f.positions[k + 2]));
  View v;
  v.viewport = {0, 0, kW, kH};
  v.camera = frame_subject(parse_camera_spec("side"), box, static_cast<float>(kW) / kH);
  v.floor = false;
  v.skins.push_back({skin, 1.0f});
  r.begin_frame();
  r.draw(v);
  std::vector<std::uint8_t> skin_rgba(kW * kH * 4), bone_rgba(kW * kH * 4);
  r.read_pixels(skin_rgba);
  v.skins.clear();
  std::vector<std::string> names;
  for (const auto& b : bones.meshes) {
    if (b.body == 0) continue;  // the treadmill is no bone
    names.push_back(b.mesh_file);
    std::vector<float> p(static_cast<std::size_t>(b.mesh.vertices.size()));
    for (Eigen::Index k = 0; k < b.mesh.vertices.size(); ++k)
      p[static_cast<std::size_t>(k)] = static_cast<float>(b.mesh.vertices.data()[k]);
    const std::span<const std::uint32_t> t(reinterpret_cast<const std::uint32_t*>(b.mesh.triangles.data()),
                                           static_cast<std::size_t>(b.mesh.triangles.size()));
    MeshDraw d;
    d.mesh = r.add_mesh(p, {}, t);
    d.colour = {0.2f, 0.85f, 0.2f};
    d.model.topLeftCorner<3, 3>() = f.x_gb[static_cast<std::size_t>(b.body)].rotation.cast<float>();
    d.model.topRightCorner<3, 1>() = f.x_gb[static_cast<std::size_t>(b.body)].translation.cast<float>();
    v.meshes.push_back(d);
  }
  r.begin_frame();
  r.draw(v);
  r.read_pixels(bone_rgba);
  const Mask skin_mask = mask_of(skin_rgba, greenish), bone_mask = mask_of(bone_rgba, greenish);
  ASSERT_GT(bone_mask.count, 1000);
  // Per bone (drawn alone), the share of its pixels outside the skin.
  std::string per_bone;
  double worst_leg = 0.0;
  for (std::size_t k = 0; k < v.meshes.size(); ++k) {
    View one = v;
    one.meshes = {v.meshes[k]};
    r.begin_frame();
    r.draw(one);
    std::vector<std::uint8_t> px(kW * kH * 4);
    r.read_pixels(px);
    const Mask m = mask_of(px, greenish);
    int out = 0;
    for (int i = 0; i < kW * kH; ++i) out += m.on[i] && !skin_mask.on[i];
    if (m.count == 0) continue;
    const double share = static_cast<double>(out) / m.count;
    if (share > 0.05) per_bone += fmt::format(" {} {:.0f}% of {} px;", names[k], 100.0 * share, m.count);
    const bool leg = names[k].find("femur") != std::string::npos || names[k].find("tibia") != std::string::npos ||
                     names[k].find("fibula") != std::string::npos || names[k].find("talus") != std::string::npos ||
                     names[k].find("patella") != std::string::npos;
    if (leg) worst_leg = std::max(worst_leg, share);
  }
  int inside = 0;
  for (int k = 0; k < kW * kH; ++k) inside += bone_mask.on[k] && skin_mask.on[k];
  // Seen from the side the bones lie within the skin's silhouette: same camera, same pose. The
  // legs do to a few percent; the trunk does not yet: the fit places the skin's back and face
  // in front of the model's spine, ribs and jaw (the fit issue's open skin-distance aim), which
  // the whole-skeleton bound below guards at today's 90 % until the fit improves.
  EXPECT_LT(worst_leg, 0.05) << "outside the skin:" << per_bone;
  EXPECT_GT(static_cast<double>(inside) / bone_mask.count, 0.88) << "outside the skin:" << per_bone;
  EXPECT_LT(bone_mask.count, skin_mask.count);
}

}  // namespace
}  // namespace osimskin::render
