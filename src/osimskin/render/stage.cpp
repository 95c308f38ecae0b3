#include "osimskin/render/stage.hpp"

#include <algorithm>
#include <deque>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/geometry/vertex_normals.hpp"
#include "osimskin/render/legend_overlay.hpp"
#include "osimskin/render/scene_parts.hpp"
#include "osimskin/render/text_raster.hpp"

namespace osimskin::render {

namespace {

struct LayoutName {
  Layout layout;
  const char* name;
};
constexpr LayoutName kLayouts[] = {{Layout::skin, "skin"},     {Layout::side_by_side, "side-by-side"},
                                   {Layout::overlay, "overlay"}, {Layout::trail, "trail"},
                                   {Layout::stages, "stages"}, {Layout::front_side, "front+side"}};

}  // namespace

Layout parse_layout(std::string_view name) {
  for (const auto& l : kLayouts) {
    if (name == l.name) return l.layout;
  }
  if (name == "side") return Layout::side_by_side;
  throw InputError("", "--layout",
                   fmt::format("'{}' is not a layout: expected skin, side-by-side, overlay, trail, stages or front+side", name));
}

const char* layout_name(Layout layout) {
  for (const auto& l : kLayouts) {
    if (l.layout == layout) return l.name;
  }
  return "?";
}

std::vector<std::string> layout_names() {
  std::vector<std::string> out;
  for (const auto& l : kLayouts) out.emplace_back(l.name);
  return out;
}

SubjectBounds subject_bounds(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const std::vector<double>& times, deform::Method method) {
  SubjectBounds out;
  // Twenty or so frames spread over the times bound the motion well; SCAPE moves the skin by
  // millimetres against DQS, which frames nothing differently, and costs a factorization.
  deform::SkinDeformer deformer(model, body, method == deform::Method::scape ? deform::Method::dqs : method);
  MatrixX3dR skin(body.rest_vertices.rows(), 3);
  std::vector<double> q(model.dof());
  const std::size_t n = std::max<std::size_t>(times.size(), 1);
  const std::size_t step = std::max<std::size_t>(1, n / 24);
  float lowest = std::numeric_limits<float>::infinity();
  const int root = root_body(model);
  for (std::size_t i = 0; i < n; i += step) {
    osim::sample_motion(motion, times.empty() ? motion.time.front() : times[i], q);
    deformer.deform(q.data(), skin);
    const Eigen::Vector3f r = deformer.x_gb()[static_cast<std::size_t>(root)].translation.cast<float>();
    for (Eigen::Index v = 0; v < skin.rows(); ++v) {
      const Eigen::Vector3f p = skin.row(v).transpose().cast<float>();
      out.world.extend(p);
      out.around_root.extend(Eigen::Vector3f(p.x() - r.x(), p.y(), p.z() - r.z()));
      lowest = std::min(lowest, p.y());
    }
  }
  out.floor_height = std::isfinite(lowest) ? lowest : 0.0f;
  return out;
}

struct Stage::Impl {
  Renderer& renderer;
  const osim::Model& model;
  const fit::FittedBody& body;
  SubjectBounds bounds;
  StageOptions options;
  int skin = -1;
  std::vector<int> ghost_skins;
  std::deque<int> ghosts;  // ghost slots in use, oldest first
  std::optional<double> last_ghost_time;
  std::vector<std::pair<int, int>> bone_meshes;  // renderer mesh id, body
  // stages: template, fitted rest, LBS, SCAPE
  int stage_skins[4] = {-1, -1, -1, -1};
  std::optional<deform::SkinDeformer> lbs, scape;
  MatrixX3dR stage_positions;
  std::vector<float> scratch_p, scratch_n, scratch_c;
  Eigen::AlignedBox3f stage_bounds[2];
  std::optional<FollowCamera> follow[2];
  View view;

  Impl(Renderer& r, const osim::Model& m, const fit::FittedBody& b, const SubjectBounds& sb, StageOptions o)
      : renderer(r), model(m), body(b), bounds(sb), options(std::move(o)) {}

  bool needs_bones() const {
    return options.layout == Layout::side_by_side || options.layout == Layout::overlay;
  }

  Camera camera_for(int slot, const CameraSpec& spec, const Viewport& vp, const AnimationFrame& frame) {
    const float aspect = static_cast<float>(vp.width) / static_cast<float>(std::max(1, vp.height));
    if (spec.kind != CameraSpec::Kind::follow) return frame_subject(spec, bounds.world, aspect);
    const Eigen::Vector3f root = frame.x_gb.at(static_cast<std::size_t>(root_body(model))).translation.cast<float>();
    if (!follow[slot]) {
      Eigen::AlignedBox3f box = bounds.around_root;
      box.translate(Eigen::Vector3f(root.x(), 0.0f, root.z()));
      const Camera base = frame_subject(spec, box, aspect);
      follow[slot].emplace(base, root);
    }
    return follow[slot]->at(root, frame.time);
  }

  void add_skeleton(const AnimationFrame& frame) {
    for (const auto& [mesh, b] : bone_meshes) {
      MeshDraw d;
      d.mesh = mesh;
      d.model = to_matrix(frame.x_gb[static_cast<std::size_t>(b)]);
      if (b == 0) {
        d.colour = kGroundGeometryColour;
        d.material = Material::plastic;
        d.cast_shadow = false;
      } else {
        d.colour = kBoneColour;
      }
      view.meshes.push_back(d);
    }
    const std::size_t muscles = frame.path_offsets.empty() ? 0 : frame.path_offsets.size() - 1;
    for (std::size_t m = 0; m < muscles; ++m) {
      const Rgb colour = muscle::muscle_line_colour(frame.activation[m]);
      for (std::size_t k = frame.path_offsets[m]; k + 1 < frame.path_offsets[m + 1]; ++k) {
        view.tubes.push_back({frame.path_points[k], frame.path_points[k + 1], options.line_radius, colour});
      }
      for (std::size_t k = frame.path_offsets[m]; k < frame.path_offsets[m + 1]; ++k) {
        // OpenSim marks path points; spheres of the tube's own radius round its joints on a
        // wrap's arc without beading it.
        const bool marked = k >= frame.path_point_marked.size() || frame.path_point_marked[k];
        view.spheres.push_back({frame.path_points[k], options.line_radius * (marked ? 1.25f : 1.0f), colour});
      }
    }
  }

  void add_points(const AnimationFrame& frame) {
    if (options.markers) {
      for (const auto& p : frame.markers) view.spheres.push_back({p, 0.009f, kMarkerColour});
    }
    if (options.joint_centres) {
      for (const auto& p : frame.joint_centres) view.spheres.push_back({p, 0.012f, kJointColour});
    }
  }

  void begin_view(const Viewport& vp, const Camera& camera, const Eigen::AlignedBox3f& shadow) {
    view.clear();
    view.viewport = vp;
    view.camera = camera;
    view.floor = true;
    view.floor_height = bounds.floor_height;
    view.shadow_region = shadow;
  }

  void push_ghost(const AnimationFrame& frame) {
    if (last_ghost_time && frame.time - *last_ghost_time < options.trail_interval - 1e-9) return;
    last_ghost_time = frame.time;
    int slot;
    if (static_cast<int>(ghosts.size()) < options.trail_ghosts) {
      slot = ghost_skins[ghosts.size()];
    } else {
      slot = ghosts.front();
      ghosts.pop_front();
    }
    renderer.update_skin(slot, frame.positions, frame.normals, frame.colours);
    ghosts.push_back(slot);
  }
};

Stage::Stage(Renderer& renderer, const osim::Model& model, const fit::FittedBody& body, const osim::BoneMeshes& bones,
             const SubjectBounds& bounds, StageOptions options, const MatrixX3dR* generic_template)
    : impl_(std::make_unique<Impl>(renderer, model, body, bounds, std::move(options))) {
  Impl& s = *impl_;
  const std::span<const std::uint32_t> triangles(reinterpret_cast<const std::uint32_t*>(body.triangles.data()),
                                                 static_cast<std::size_t>(body.triangles.size()));
  s.skin = renderer.add_skin(triangles, body.vertex_count());
  if (s.options.layout == Layout::trail) {
    for (int k = 0; k < s.options.trail_ghosts; ++k) s.ghost_skins.push_back(renderer.add_skin(triangles, body.vertex_count()));
  }
  if (s.needs_bones()) {
    for (const auto& b : bones.meshes) {
      const std::vector<float> p = to_floats(b.mesh.vertices);
      const std::vector<float> n = b.mesh.normals.rows() == b.mesh.vertices.rows() ? to_floats(b.mesh.normals) : std::vector<float>{};
      const std::span<const std::uint32_t> t(reinterpret_cast<const std::uint32_t*>(b.mesh.triangles.data()),
                                             static_cast<std::size_t>(b.mesh.triangles.size()));
      s.bone_meshes.emplace_back(renderer.add_mesh(p, n, t), b.body);
    }
  }
  if (s.options.layout == Layout::stages) {
    for (int& id : s.stage_skins) id = renderer.add_skin(triangles, body.vertex_count());
    const std::vector<float> skin_colour = [&] {
      std::vector<float> c(3 * body.vertex_count());
      for (std::size_t v = 0; v < body.vertex_count(); ++v) std::copy_n(s.options.legend_spec ? s.options.legend_spec->gradient.front().data()
                                                                                               : muscle::ColourOptions{}.skin.data(), 3, &c[3 * v]);
      return c;
    }();
    const auto upload_rest = [&](int id, const MatrixX3dR& v, int slot) {
      const std::vector<float> p = to_floats(v);
      std::vector<float> n(p.size());
      geometry::vertex_normals(v, body.triangles, n);
      renderer.update_skin(id, p, n, skin_colour);
      s.stage_bounds[slot] = bounds_of(p);
    };
    if (generic_template != nullptr && generic_template->rows() == body.rest_vertices.rows()) {
      upload_rest(s.stage_skins[0], *generic_template, 0);
    } else {
      s.stage_skins[0] = -1;
    }
    upload_rest(s.stage_skins[1], body.rest_vertices, 1);
    s.lbs.emplace(model, body, deform::Method::lbs);
    s.scape.emplace(model, body, deform::Method::scape);
    s.stage_positions.resize(body.rest_vertices.rows(), 3);
  }
}

Stage::~Stage() = default;

const StageOptions& Stage::options() const { return impl_->options; }

void Stage::add_ghost(const AnimationFrame& frame) {
  if (impl_->options.layout == Layout::trail) impl_->push_ghost(frame);
}

void Stage::draw(const AnimationFrame& frame, Image& out) {
  Impl& s = *impl_;
  Renderer& r = s.renderer;
  const int w = r.width(), h = r.height();
  r.update_skin(s.skin, frame.positions, frame.normals, frame.colours);
  r.begin_frame();
  const Eigen::AlignedBox3f skin_box = bounds_of(frame.positions);
  std::vector<std::pair<Viewport, std::string>> titles;
  switch (s.options.layout) {
    case Layout::skin:
    case Layout::overlay: {
      const Viewport vp{0, 0, w, h};
      s.begin_view(vp, s.camera_for(0, s.options.camera, vp, frame), skin_box);
      if (s.options.layout == Layout::overlay) s.add_skeleton(frame);
      s.add_points(frame);
      s.view.skins.push_back({s.skin, s.options.layout == Layout::overlay ? 0.35f : 1.0f});
      r.draw(s.view);
      break;
    }
    case Layout::side_by_side: {
      const Viewport left{0, 0, w / 2, h}, right{w / 2, 0, w - w / 2, h};
      const Camera camera = s.camera_for(0, s.options.camera, left, frame);
      s.begin_view(left, camera, skin_box);
      s.add_points(frame);
      s.view.skins.push_back({s.skin, 1.0f});
      r.draw(s.view);
      s.begin_view(right, camera, skin_box);
      s.add_skeleton(frame);
      s.add_points(frame);
      r.draw(s.view);
      break;
    }
    case Layout::front_side: {
      const Viewport left{0, 0, w / 2, h}, right{w / 2, 0, w - w / 2, h};
      CameraSpec front;
      front.kind = CameraSpec::Kind::front;
      s.begin_view(left, s.camera_for(0, front, left, frame), skin_box);
      s.add_points(frame);
      s.view.skins.push_back({s.skin, 1.0f});
      r.draw(s.view);
      CameraSpec side = s.options.camera;
      if (side.kind == CameraSpec::Kind::front || side.kind == CameraSpec::Kind::back || side.kind == CameraSpec::Kind::top) {
        side.kind = CameraSpec::Kind::follow;
      }
      s.begin_view(right, s.camera_for(1, side, right, frame), skin_box);
      s.add_points(frame);
      s.view.skins.push_back({s.skin, 1.0f});
      r.draw(s.view);
      titles.push_back({left, "front"});
      titles.push_back({right, "side"});
      break;
    }
    case Layout::trail: {
      s.push_ghost(frame);
      const Viewport vp{0, 0, w, h};
      CameraSpec spec = s.options.camera;
      if (spec.kind == CameraSpec::Kind::follow) spec.kind = CameraSpec::Kind::side;  // ghosts need a still camera
      Eigen::AlignedBox3f region = s.bounds.world;
      s.begin_view(vp, s.camera_for(0, spec, vp, frame), region);
      const std::size_t n = s.ghosts.size();
      for (std::size_t k = 0; k + 1 < n; ++k) {  // the newest ghost is this frame
        const float age = static_cast<float>(n - 1 - k) / static_cast<float>(std::max<std::size_t>(1, n - 1));
        s.view.skins.push_back({s.ghosts[k], 0.55f - 0.35f * age});
      }
      s.view.skins.push_back({s.skin, 1.0f});
      s.add_points(frame);
      r.draw(s.view);
      break;
    }
    case Layout::stages: {
      const int n = 4;
      const char* names[n] = {"template", "fitted", "LBS", "SCAPE"};
      s.lbs->deform(frame.q.data(), s.stage_positions);
      s.scratch_p = to_floats(s.stage_positions);
      s.scratch_n.resize(s.scratch_p.size());
      geometry::vertex_normals(s.stage_positions, s.body.triangles, s.scratch_n);
      r.update_skin(s.stage_skins[2], s.scratch_p, s.scratch_n, frame.colours);
      s.scape->deform(frame.q.data(), s.stage_positions);
      s.scratch_p = to_floats(s.stage_positions);
      geometry::vertex_normals(s.stage_positions, s.body.triangles, s.scratch_n);
      r.update_skin(s.stage_skins[3], s.scratch_p, s.scratch_n, frame.colours);
      CameraSpec spec = s.options.camera;
      if (spec.kind == CameraSpec::Kind::follow) spec.kind = CameraSpec::Kind::side;
      for (int k = 0; k < n; ++k) {
        const Viewport vp{k * w / n, 0, (k + 1) * w / n - k * w / n, h};
        if (s.stage_skins[k] < 0) continue;
        const Eigen::AlignedBox3f box = k < 2 ? s.stage_bounds[k] : skin_box;
        // Each stage is framed on its own box, with the height of the tallest so sizes compare.
        Eigen::AlignedBox3f framed = box;
        framed.extend(Eigen::Vector3f(box.center().x(), box.min().y() + s.stage_bounds[1].sizes().y(), box.center().z()));
        const float aspect = static_cast<float>(vp.width) / static_cast<float>(vp.height);
        s.begin_view(vp, frame_subject(spec, framed, aspect), box);
        s.view.floor_height = box.min().y();
        s.view.skins.push_back({s.stage_skins[k], 1.0f});
        r.draw(s.view);
        titles.push_back({vp, names[k]});
      }
      break;
    }
  }
  if (out.width != w || out.height != h) out = Image(w, h);
  r.read_pixels(out.rgba);

  const float scale = static_cast<float>(h) / 720.0f;
  if (!titles.empty()) {
    const TextRasterizer& text = shared_text_rasterizer(std::max(12, static_cast<int>(26.0f * scale)));
    for (const auto& [vp, title] : titles) {
      const int x = vp.x + (vp.width - text.width(title)) / 2;
      text.draw(out, x, vp.y + static_cast<int>(16.0f * scale) + text.ascent(), title, {40, 44, 52, 255});
    }
  }
  if (s.options.legend && s.options.legend_spec) {
    const muscle::Legend& l = *s.options.legend_spec;
    LegendSpec spec{l.title, {}, l.ticks};
    spec.gradient.assign(l.gradient.begin(), l.gradient.end());
    // Layouts with view titles keep the top free for them.
    draw_legend(out, spec, titles.empty() ? Corner::TopRight : Corner::BottomRight);  // sizes itself from the image height
  }
  if (s.options.caption) draw_label(out, Corner::BottomLeft, fmt::format("t = {:.2f} s", frame.time));
}

}  // namespace osimskin::render
