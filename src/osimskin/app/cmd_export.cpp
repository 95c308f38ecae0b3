// `osimskin export MODEL MOTION ... -o OUT`: the skin for other tools and for people.
//   .obj            one frame's deformed skin (and, with --bones FILE, the posed bone meshes)
//   .glb / .gltf    the whole motion as glTF 2.0, skinned or baked (export/gltf_export.hpp)
//   .html           a self-contained web page that plays it (export/web_page.hpp)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/export_job.hpp"
#include "osimskin/app/input_options.hpp"
#include "osimskin/app/option_error.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/export/gltf_export.hpp"
#include "osimskin/export/web_page.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/kinematics.hpp"

#ifndef OSIMSKIN_WEB_PAGE
#define OSIMSKIN_WEB_PAGE ""  // the build defines the built template's path in the build tree
#endif

namespace osimskin::app {

namespace {

std::filesystem::path data_dir_or_empty(const GlobalOptions& g) {
  try {
    return resolve_data_dir(g.data_dir);
  } catch (const InputError&) {
    return {};
  }
}

void check_output_folder(const std::filesystem::path& out) {
  if (!out.parent_path().empty() && !std::filesystem::is_directory(out.parent_path())) {
    throw InputError(out.string(), "", "the output folder does not exist");
  }
}

void run_obj_export(const ExportArgs& a, const GlobalOptions& g) {
  const osim::Model model = load_model(a.model, a.scale_set);
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  if (a.frame < 0 || static_cast<std::size_t>(a.frame) >= motion.frames()) {
    throw InputError(a.motion.string(), "",
                     fmt::format("--frame {} is outside the motion (frames 0 .. {})", a.frame, motion.frames() - 1));
  }
  if (a.bones_given && a.bones.empty())
    throw InputError("", "--bones", "with an .obj skin, --bones needs the bone file to write (bones.obj)");
  const fit::FittedBody body = load_or_fit(model, a.model, a.scale_set, a.fit, a.template_name, g, a.subdivide);
  frames::FrameOptions fo = frame_options(a);
  fo.parts = {.skin = true, .normals = false, .colours = false, .paths = false, .points = false, .stage_skins = false};
  frames::FrameSource source =
      frames::FrameSource::at_rows(model, body, motion, nullptr, {static_cast<std::size_t>(a.frame)}, fo);
  frames::Frame frame;
  source.evaluate(0, frame);
  const MatrixX3dR& skin = frame.skin;
  const std::string method = source.deform_description();
  write_skin_obj(a.out, skin, body.triangles,
                 fmt::format("osimskin: {} at t = {:.4f} s (frame {}), {} skinning, metres, OpenSim axes", model.name,
                             motion.time[static_cast<std::size_t>(a.frame)], a.frame, method));
  say(g, fmt::format("wrote {} ({} vertices, {} skinning)", a.out.string(), skin.rows(), method));
  std::size_t meshes = 0;
  if (!a.bones.empty()) {
    const std::filesystem::path data_dir = data_dir_or_empty(g);
    const std::vector<RigidTransform>& x = frame.x_gb;
    write_file_atomically(a.bones, [&](std::ostream& out) {
      out << "# osimskin: bone meshes of " << model.name << " posed in ground, metres\n";
      std::size_t base = 1;
      for (std::size_t b = 0; b < model.bodies.size(); ++b) {
        for (const auto& geo : model.bodies[b].geometry) {
          if (!geo.visible) continue;  // OpenSim does not draw it
          const auto file = io::find_geometry_file(geo.mesh_file, a.model.parent_path(), g.geometry_dirs, data_dir);
          if (!file) {
            warn(g, "bone mesh " + geo.mesh_file + " not found");
            continue;
          }
          const io::TriangleMesh mesh = io::read_mesh(*file);
          out << "o " << model.bodies[b].name << ":" << geo.mesh_file << '\n';
          for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
            const Eigen::Vector3d p =
                x[b].apply(geo.offset.apply(mesh.vertices.row(v).transpose().cwiseProduct(geo.scale_factors)));
            out << fmt::format("v {:.6f} {:.6f} {:.6f}\n", p.x(), p.y(), p.z());
          }
          for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
            out << "f " << base + static_cast<std::size_t>(mesh.triangles(f, 0)) << ' '
                << base + static_cast<std::size_t>(mesh.triangles(f, 1)) << ' '
                << base + static_cast<std::size_t>(mesh.triangles(f, 2)) << '\n';
          }
          base += static_cast<std::size_t>(mesh.vertices.rows());
          ++meshes;
        }
      }
    });
    say(g, fmt::format("wrote {} ({} bone meshes)", a.bones.string(), meshes));
  }
  if (g.json) {
    print_json({{"skin", a.out.string()},
                {"vertices", skin.rows()},
                {"triangles", body.triangles.rows()},
                {"deform", method},
                {"frame", a.frame},
                {"time", motion.time[static_cast<std::size_t>(a.frame)]},
                {"bones", a.bones.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.bones.string())},
                {"bone_meshes", meshes}});
  }
}

// "FROM:TO" motion rows, inclusive; InputError naming the option for anything else or for rows
// outside the motion.
std::pair<std::size_t, std::size_t> frame_range(const std::string& text, const osim::Motion& motion,
                                                const std::filesystem::path& file) {
  if (text.empty()) return {0, motion.frames() - 1};
  const auto colon = text.find(':');
  long from = 0, to = 0;
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    std::size_t used = 0;
    from = std::stol(text.substr(0, colon), &used);
    if (used != colon) throw std::invalid_argument("junk");
    to = std::stol(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    throw InputError("", "--frames", fmt::format("'{}' is not FROM:TO (motion rows, 0-based, inclusive)", text));
  }
  if (from < 0 || to < from || static_cast<std::size_t>(to) >= motion.frames()) {
    throw InputError(file.string(), "--frames",
                     fmt::format("{} is outside the motion (rows 0 .. {}, FROM <= TO)", text, motion.frames() - 1));
  }
  return {static_cast<std::size_t>(from), static_cast<std::size_t>(to)};
}

}  // namespace

void run_gltf_export(const ExportArgs& a, const GlobalOptions& g, bool html) {
  const auto started = std::chrono::steady_clock::now();
  const std::string form = a.form.empty() ? (html ? "baked" : "skinned") : a.form;
  if (form != "skinned" && form != "baked")
    throw InputError("", "--gltf", fmt::format("'{}' is not skinned or baked", form));
  const bool baked = form == "baked";
  const std::string compress = a.compress.empty() ? (baked ? "meshopt" : "none") : a.compress;
  if (!(a.fps > 0 && a.fps <= 1000))
    throw InputError("", "--fps", fmt::format("{} is not a rate in (0, 1000] frames per second", a.fps));
  if (a.max_frames < 2) throw InputError("", "--max-frames", "at least 2 frames are needed");
  if (!a.bones.empty())
    throw InputError("", "--bones", "with a glTF or web page, --bones is a flag (the bones go into the same file)");
  std::string page_template;
  if (html) {
    const auto path = exporter::page_template_path(a.page_template, OSIMSKIN_WEB_PAGE);
    if (!path) {
      throw InputError(a.out.string(), "",
                       "this osimskin was built without the web page (build it with `scripts/web-build.sh` and pass "
                       "--page-template FILE, or set OSIMSKIN_WEB_PAGE)");
    }
    page_template = exporter::read_page_template(*path);
  }

  const osim::Model model = load_model(a.model, a.scale_set);
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  const auto [row0, row1] = frame_range(a.frames, motion, a.motion);
  // An activation file is read before the fit, so that a wrong one fails fast.
  const std::optional<muscle::Activations> activations = load_activations(model, a, g, false);
  muscle::ColourOptions colours;
  colours.mode = a.colour_mode == "paper" ? muscle::ColourMode::paper : muscle::ColourMode::map;
  colours.map = a.colour_map;
  if (colours.mode == muscle::ColourMode::map) (void)muscle::colour_map(colours.map);  // an unknown map fails here
  std::vector<bool> shown;
  if (!a.muscles.empty()) shown = for_option("--muscles", [&] { return muscle::select_muscles(model, a.muscles); });

  const fit::FittedBody body = load_or_fit(model, a.model, a.scale_set, a.fit, a.template_name, g, a.subdivide);

  // Samples: by time at --fps, fewer when a baked file would carry too many frames.
  double fps = a.fps;
  const double t0 = motion.time[row0], t1 = motion.time[row1];
  std::vector<double> times = row1 > row0 ? frames::sample_times(t0, t1, fps, 1.0, true) : std::vector<double>{t0};
  if (times.size() == 1) times.push_back(t0 + 1.0 / fps);  // one row: a still, held for one frame
  if (baked && times.size() > static_cast<std::size_t>(a.max_frames)) {
    fps = static_cast<double>(a.max_frames - 1) / (t1 - t0) * (1 - 1e-9);
    times = frames::sample_times(t0, t1, fps, 1.0, true);
    warn(g, fmt::format("baked: {:.4g} s at {} fps would be more than --max-frames {} frames; sampling at {:.2f} fps",
                        t1 - t0, a.fps, a.max_frames, fps));
  }
  const std::size_t k_count = times.size(), nb = model.bodies.size(), nv = body.vertex_count();

  exporter::ExportScene scene;
  scene.model = &model;
  scene.body = &body;
  scene.time_offset = t0;
  scene.motion_name = a.motion.filename().string();
  scene.muscle_lines = a.muscle_lines;
  scene.x_gb.resize(k_count * nb);
  for (const double t : times) scene.times.push_back(t - t0);
  // A skinned file carries the bind pose and the bones (a viewer skins by LBS); a baked one the
  // skin of every sample, deformed here.
  frames::FrameOptions fo = frame_options(a);
  fo.areas.falloff = a.falloff;
  fo.shown_muscles = shown;
  fo.parts = {.skin = baked, .normals = false, .colours = false, .paths = false, .points = false, .stage_skins = false};
  frames::FrameSource source(model, body, motion, activations ? &*activations : nullptr, times, fo);
  if (baked) scene.baked.resize(k_count * nv * 3);
  scene.deform = baked ? source.deform_description() : std::string("lbs");
  {
    Progress progress(baked ? "deform " + a.deform : std::string("poses"), k_count, !g.quiet && !g.json);
    frames::Frame frame;
    for (std::size_t k = 0; k < k_count; ++k) {
      source.evaluate(k, frame);
      std::copy(frame.x_gb.begin(), frame.x_gb.end(), scene.x_gb.begin() + static_cast<std::ptrdiff_t>(k * nb));
      if (baked)
        std::copy(frame.positions.begin(), frame.positions.end(),
                  scene.baked.begin() + static_cast<std::ptrdiff_t>(k * nv * 3));
      progress.update(k + 1);
    }
    progress.finish();
  }

  exporter::MuscleActivity activity;
  if (activations) {
    for (const auto& w : source.activations().warnings) warn(g, a.activations.string() + ": " + w);
    activity.influence = source.influence();
    activity.activations = source.activations().a;
    activity.intensity.scale =
        a.intensity_scale == "activation" ? muscle::IntensityScale::activation : muscle::IntensityScale::force;
    activity.colours = colours;
    activity.source = a.activations.filename().string();
    scene.activity = &activity;
  }

  if (a.bones_given) {
    const std::filesystem::path data_dir = data_dir_or_empty(g);
    osim::BoneMeshes meshes = osim::load_bone_meshes(model, a.model.parent_path(), g.geometry_dirs, data_dir);
    for (const auto& missing : meshes.missing) warn(g, "bone mesh " + missing + " not found");
    for (auto& bone : meshes.meshes) {
      if (bone.body != 0) scene.bones.push_back(std::move(bone));  // ground's geometry (a floor) is no bone
    }
  }

  exporter::GltfOptions options;
  options.form = baked ? exporter::GltfForm::baked : exporter::GltfForm::skinned;
  options.meshopt = compress == "meshopt";
  options.colour_fallback = !a.no_colour_fallback;
  const gltf::Document doc = exporter::build_gltf(scene, options);
  const std::string ext = a.out.extension().string();
  std::string bytes;
  if (html) {
    const std::string title =
        a.title.empty() ? fmt::format("{} — {}", model.name, a.motion.filename().string()) : a.title;
    bytes = exporter::fill_page(page_template, doc.glb(), title);
  } else {
    bytes = ext == ".gltf" ? doc.gltf_embedded() : doc.glb();
  }
  write_file_atomically(
      a.out, [&](std::ostream& out) { out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  say(g, fmt::format("wrote {} ({}, {} skin, {} samples at {:.3g} fps over {:.4g} s, {}{}; {:.2f} MB in {:.2f} s)",
                     a.out.string(), form, scene.deform, k_count, fps, times.back() - t0,
                     compress == "meshopt" ? "meshopt-compressed" : "uncompressed",
                     activations ? ", muscle activity" : "", static_cast<double>(bytes.size()) / 1e6, seconds));
  if (g.json) {
    print_json({{"output", a.out.string()},
                {"format", html ? "html" : ext.substr(1)},
                {"form", form},
                {"deform", scene.deform},
                {"compress", compress},
                {"bytes", bytes.size()},
                {"seconds", seconds},
                {"samples", k_count},
                {"fps", fps},
                {"time_start", t0},
                {"duration", times.back() - t0},
                {"bodies", nb},
                {"vertices", nv},
                {"triangles", body.triangle_count()},
                {"muscle_activity", activations.has_value()},
                {"bone_meshes", scene.bones.size()},
                {"muscle_lines", a.muscle_lines}});
  }
}

namespace {

void run_export(const ExportArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model},
                      {"MOTION", a.motion},
                      {"--scale-set", a.scale_set},
                      {"--fit", a.fit},
                      {"--activations", a.activations}},
                     {{"-o", a.out}, {"--bones", a.bones}});
  const std::string ext = ascii_lower(a.out.extension().string());
  if (ext != ".obj" && ext != ".glb" && ext != ".gltf" && ext != ".html") {
    throw InputError(a.out.string(), "",
                     "export writes .obj (one frame), .glb or .gltf (glTF 2.0) or .html (a web page)");
  }
  check_output_folder(a.out);
  if (ext == ".obj") {
    run_obj_export(a, g);
  } else {
    run_gltf_export(a, g, ext == ".html");
  }
}

}  // namespace

void add_export(CLI::App& app, GlobalOptions& g) {
  auto* cmd =
      app.add_subcommand("export", "Write the skin as OBJ (one frame), glTF 2.0 (.glb/.gltf) or a web page (.html)");
  auto a = std::make_shared<ExportArgs>();
  add_input_options(*cmd, *a, {.deform_help = "Skinning: lbs, dqs or scape (OBJ and baked glTF)"});
  cmd->add_option("-o,--output", a->out, "The file to write: .obj, .glb, .gltf or .html")->required();
  cmd->add_option("--frame", a->frame, "OBJ: the motion row to export (0-based)")->capture_default_str();
  auto* bones = cmd->add_option("--bones", a->bones,
                                "OBJ: also write the bone meshes posed in ground to FILE; glTF/HTML: include them")
                    ->expected(0, 1);
  cmd->add_option("--gltf", a->form, "glTF form: skinned (default for .glb/.gltf) or baked (default for .html)");
  cmd->add_option("--compress", a->compress, "none (default for skinned) or meshopt (default for baked)")
      ->check(CLI::IsMember({"none", "meshopt"}));
  cmd->add_option("--fps", a->fps, "Samples per second of motion time (glTF/HTML)")->capture_default_str();
  cmd->add_option("--frames", a->frames, "FROM:TO motion rows to export, 0-based, inclusive (glTF/HTML; default all)");
  cmd->add_option("--max-frames", a->max_frames, "Most samples a baked file carries (fewer fps beyond)")
      ->capture_default_str();
  cmd->add_flag("--muscle-lines", a->muscle_lines, "Include the muscle paths as lines coloured by activation");
  cmd->add_option("--muscles", a->muscles, "Only these muscles colour the skin (a,b,c; * matches any run)");
  cmd->add_flag("--falloff", a->falloff, "Muscle areas fade out towards their edge instead of a hard 8 cm edge");
  cmd->add_option("--colours", a->colour_mode, "Skin colouring: map (default) or paper (added to red)")
      ->check(CLI::IsMember({"map", "paper"}));
  cmd->add_option("--colour-map", a->colour_map, "Colour map of the map mode")->capture_default_str();
  cmd->add_option("--intensity", a->intensity_scale, "force (eq. 5, default) or activation")
      ->check(CLI::IsMember({"force", "activation"}));
  cmd->add_flag("--no-colour-fallback", a->no_colour_fallback,
                "Leave out the COLOR_0 morph targets that generic viewers play");
  cmd->add_option("--page-template", a->page_template, "HTML: the built page template (default: the build's)");
  cmd->add_option("--title", a->title, "HTML: the page title");
  cmd->callback([a, bones, &g] {
    a->bones_given = bones->count() > 0;
    run_export(*a, g);
  });
}

}  // namespace osimskin::app
