// `osimskin demo [-o DIR]`: the main job on the embedded default, the gait2392 walk with its
// Static Optimization activations from the shared data: the model's summary, the walk's body
// kinematics and muscle lengths, the fitted skin, a stance and a swing frame as OBJ, then the
// pictures: a side-by-side MP4 (skin beside the skeleton with muscle lines), a GIF, a front+side
// PNG at stance and at swing, and the glTF and self-contained web page of the walk.
#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/app/export_job.hpp"
#include "osimskin/app/option_error.hpp"
#include "osimskin/app/render_job.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/fit/fit.hpp"
#include "osimskin/fit/fit_file.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::app {

namespace {

constexpr const char* kDemoModel =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim";
constexpr const char* kDemoMotion =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_walk1_Kinematics.sto";
constexpr const char* kDemoActivations =
    "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/"
    "subject01_StaticOptimization_activation.sto";
// The right leg in late stance (push-off: soleus 0.69, gastrocnemii 0.44 and 0.22 in the Static
// Optimization result) and in swing (every calf muscle near 0.01); this walk is on a treadmill.
constexpr std::pair<const char*, double> kDemoMoments[] = {{"stance", 1.30}, {"swing", 1.55}};

void run_demo(const std::filesystem::path& out_dir, const GlobalOptions& g) {
  const auto data = for_option("--data", [&] { return resolve_data_dir(g.data_dir); });
  const auto model_file = data / kDemoModel;
  const auto motion_file = data / kDemoMotion;
  const auto activations_file = data / kDemoActivations;
  for (const auto& f : {model_file, motion_file, activations_file}) {
    if (!std::filesystem::exists(f)) throw InputError(f.string(), "", "demo input missing from the data folder");
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir.string(), "", "cannot create the output folder: " + ec.message());

  const osim::Model model = load_model(model_file, {});
  const osim::Motion motion = load_motion(model, motion_file, false, false, g);
  say(g, fmt::format("model {}: {} bodies, {} joints, {} coordinates, {} markers, {} muscles, {:.2f} kg", model.name,
                     model.bodies.size(), model.joints.size(), model.dof(), model.markers.size(), model.muscles.size(),
                     model.total_mass()));

  io::Table bodies = body_kinematics_table(model, motion.frames()), lengths;
  lengths.name = "Length";
  for (const auto& m : model.muscles) lengths.labels.push_back(m.name);
  const auto frames = static_cast<Eigen::Index>(motion.frames());
  lengths.values.resize(frames, static_cast<Eigen::Index>(lengths.labels.size()));
  std::vector<RigidTransform> x(model.bodies.size());
  Progress progress("demo", motion.frames(), !g.quiet && !g.json);
  for (Eigen::Index f = 0; f < frames; ++f) {
    const double* q = motion.frame(static_cast<std::size_t>(f));
    osim::body_transforms(model, q, x);
    set_body_kinematics_row(model, x, false, bodies, f);
    for (std::size_t m = 0; m < model.muscles.size(); ++m) {
      lengths.values(f, static_cast<Eigen::Index>(m)) = osim::muscle_length(model, model.muscles[m], q, x);
    }
    progress.update(static_cast<std::size_t>(f + 1));
  }
  progress.finish();
  bodies.time = motion.time;
  lengths.time = motion.time;
  const auto bodies_out = out_dir / "demo_BodyKinematics_pos.sto";
  const auto lengths_out = out_dir / "demo_muscle_lengths.sto";
  io::write_storage(bodies_out, bodies);
  io::write_storage(lengths_out, lengths);
  // The skin: the MakeHuman template fitted to the model, and a stance and a swing frame of the
  // walk deformed by dual quaternion skinning, as OBJ files (the pictures, glTF and page follow).
  const fit::FittedBody body = load_or_fit(model, model_file, {}, {}, "makehuman", g);
  const auto fit_out = out_dir / "demo_body.fit";
  fit::write_fit(fit_out, body, nlohmann::json::object());
  nlohmann::json skins = nlohmann::json::object();
  frames::FrameOptions skin_options;
  skin_options.parts = {
      .skin = true, .normals = false, .colours = false, .paths = false, .points = false, .stage_skins = false};
  for (const auto& [name, time] : kDemoMoments) {
    std::size_t f = 0;
    while (f + 1 < motion.frames() && motion.time[f] < time) ++f;
    frames::FrameSource source = frames::FrameSource::at_rows(model, body, motion, nullptr, {f}, skin_options);
    frames::Frame frame;
    source.evaluate(0, frame);
    const MatrixX3dR& skin = frame.skin;
    const std::string method = source.deform_description();
    const auto file = out_dir / (std::string("demo_skin_") + name + ".obj");
    write_skin_obj(
        file, skin, body.triangles,
        fmt::format("osimskin demo: {} at t = {:.3f} s ({}), {} skinning", model.name, motion.time[f], name, method));
    skins[name] = file.string();
  }
  // The pictures, from one load of the inputs (the fit comes from the cache written above).
  GlobalOptions quiet = g;
  quiet.json = false;
  quiet.quiet = g.quiet || g.json;
  InputArgs input_args;
  input_args.model = model_file;
  input_args.motion = motion_file;
  input_args.activations = activations_file;
  input_args.fit = fit_out;
  const RenderInputs inputs = load_render_inputs(input_args, false, quiet);
  nlohmann::json pictures = nlohmann::json::object();
  {
    RenderSettings s;
    s.stage.layout = render::Layout::side_by_side;
    pictures["mp4"] = render_output(inputs, s, out_dir / "demo_side_by_side.mp4", quiet);
  }
  {
    RenderSettings s;
    s.width = 640;
    s.height = 360;
    s.fps = 15;
    s.stage.layout = render::Layout::skin;
    pictures["gif"] = render_output(inputs, s, out_dir / "demo_walk.gif", quiet);
  }
  for (const auto& [name, time] : kDemoMoments) {
    RenderSettings s;
    s.stage.layout = render::Layout::front_side;
    s.time_range = std::pair{time, time};
    pictures[std::string("png_") + name] =
        render_output(inputs, s, out_dir / (std::string("demo_front_side_") + name + ".png"), quiet);
  }
  for (const auto& [ext, html] : {std::pair<const char*, bool>{".glb", false}, {".html", true}}) {
    ExportArgs e;
    e.model = model_file;
    e.motion = motion_file;
    e.activations = activations_file;
    e.fit = fit_out;
    e.out = out_dir / (std::string("demo_walk") + ext);
    e.bones_given = true;
    e.muscle_lines = true;
    e.title = "osimskin demo: gait2392 walk with Static Optimization activations";
    run_gltf_export(e, quiet, html);
    pictures[ext + 1] = e.out.string();
  }
  if (g.json) {
    print_json({{"model", model_file.string()},
                {"motion", motion_file.string()},
                {"activations", activations_file.string()},
                {"frames", motion.frames()},
                {"outputs",
                 {{"bodies", bodies_out.string()},
                  {"muscle_lengths", lengths_out.string()},
                  {"fit", fit_out.string()},
                  {"skins", skins},
                  {"pictures", pictures}}}});
  } else {
    say(g, "wrote " + bodies_out.string());
    say(g, "wrote " + lengths_out.string());
    say(g, "wrote " + fit_out.string());
    for (const auto& [name, file] : skins.items()) say(g, "wrote " + file.get<std::string>() + " (" + name + ")");
    say(g, "the demo's pictures are in " + out_dir.string() +
               ": open demo_walk.html in a browser, or play demo_side_by_side.mp4");
  }
}

}  // namespace

void add_demo(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("demo", "The main job on the shared demo data (gait2392 walk)");
  auto out = std::make_shared<std::filesystem::path>("osimskin-demo");
  cmd->add_option("-o,--output", *out, "Output folder (created if missing)")->capture_default_str();
  cmd->callback([out, &g] { run_demo(*out, g); });
}

}  // namespace osimskin::app
