#include "osimskin/render/stage.hpp"

#include <algorithm>
#include <deque>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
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
constexpr LayoutName kLayouts[] = {{Layout::skin, "skin"},       {Layout::side_by_side, "side-by-side"},
                                   {Layout::overlay, "overlay"}, {Layout::trail, "trail"},
                                   {Layout::stages, "stages"},   {Layout::front_side, "front+side"}};

}  // namespace

Layout parse_layout(std::string_view name) {
  for (const auto& l : kLayouts) {
    if (name == l.name) return l.layout;
  }
  if (name == "side") return Layout::side_by_side;
  throw InputError(
      "", "layout",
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
  std::vector<BoneMeshId> bone_meshes;
  // stages: template, fitted rest, LBS, SCAPE
  int stage_skins[4] = {-1, -1, -1, -1};
  Eigen::AlignedBox3f stage_bounds[2];
  std::optional<FollowCamera> follow[2];
  View view;

  Impl(Renderer& r, const osim::Model& m, const fit::FittedBody& b, const SubjectBounds& sb, StageOptions o)
      : renderer(r), model(m), body(b), bounds(sb), options(std::move(o)) {}

  bool needs_bones() const { return options.layout == Layout::side_by_side || options.layout == Layout::overlay; }

  Camera camera_for(int slot, const CameraSpec& spec, const Viewport& vp, const frames::Frame& frame) {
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

  void add_skeleton(const frames::Frame& frame) {
    add_bones(view, bone_meshes, frame);
    add_muscle_lines(view, frame, options.line_radius);
  }

  void add_points(const frames::Frame& frame) {
    if (options.markers) add_markers(view, frame);
    if (options.joint_centres) add_joint_centres(view, frame);
  }

  void begin_view(const Viewport& vp, const Camera& camera, const Eigen::AlignedBox3f& shadow) {
    view.clear();
    view.viewport = vp;
    view.camera = camera;
    view.floor = true;
    view.floor_height = bounds.floor_height;
    view.shadow_region = shadow;
  }

  void push_ghost(const frames::Frame& frame) {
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
    for (int k = 0; k < s.options.trail_ghosts; ++k)
      s.ghost_skins.push_back(renderer.add_skin(triangles, body.vertex_count()));
  }
  if (s.needs_bones()) s.bone_meshes = add_bone_meshes(renderer, bones);
  if (s.options.layout == Layout::stages) {
    for (int& id : s.stage_skins) id = renderer.add_skin(triangles, body.vertex_count());
    const std::vector<float> skin_colour = [&] {
      std::vector<float> c(3 * body.vertex_count());
      for (std::size_t v = 0; v < body.vertex_count(); ++v)
        std::copy_n(s.options.legend_spec ? s.options.legend_spec->gradient.front().data()
                                          : muscle::ColourOptions{}.skin.data(),
                    3, &c[3 * v]);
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
  }
}

Stage::~Stage() = default;

const StageOptions& Stage::options() const { return impl_->options; }

void Stage::add_ghost(const frames::Frame& frame) {
  if (impl_->options.layout == Layout::trail) impl_->push_ghost(frame);
}

void Stage::draw(const frames::Frame& frame, Image& out) {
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
      if (side.kind == CameraSpec::Kind::front || side.kind == CameraSpec::Kind::back ||
          side.kind == CameraSpec::Kind::top) {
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
      if (frame.lbs_positions.empty() || frame.scape_positions.empty()) {
        throw std::invalid_argument(
            "Stage: the stages layout needs frames with their stage skins (FrameParts::stage_skins)");
      }
      r.update_skin(s.stage_skins[2], frame.lbs_positions, frame.lbs_normals, frame.colours);
      r.update_skin(s.stage_skins[3], frame.scape_positions, frame.scape_normals, frame.colours);
      CameraSpec spec = s.options.camera;
      if (spec.kind == CameraSpec::Kind::follow) spec.kind = CameraSpec::Kind::side;
      for (int k = 0; k < n; ++k) {
        const Viewport vp{k * w / n, 0, (k + 1) * w / n - k * w / n, h};
        if (s.stage_skins[k] < 0) continue;
        const Eigen::AlignedBox3f box = k < 2 ? s.stage_bounds[k] : skin_box;
        // Each stage is framed on its own box, with the height of the tallest so sizes compare.
        Eigen::AlignedBox3f framed = box;
        framed.extend(
            Eigen::Vector3f(box.center().x(), box.min().y() + s.stage_bounds[1].sizes().y(), box.center().z()));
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
    draw_legend(out, spec,
                titles.empty() ? Corner::TopRight : Corner::BottomRight);  // sizes itself from the image height
  }
  if (s.options.caption) draw_label(out, Corner::BottomLeft, fmt::format("t = {:.2f} s", frame.time));
}

}  // namespace osimskin::render
