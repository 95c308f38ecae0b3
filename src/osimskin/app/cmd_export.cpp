// `osimskin export MODEL MOTION --frame N -o skin.obj [--bones bones.obj]`: one frame's deformed
// skin as OBJ, and the model's bone meshes posed in ground, for inspection in any 3D tool.
#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::app {

namespace {

struct ExportArgs {
  std::filesystem::path model, motion, scale_set, fit, out, bones;
  std::string deform = "dqs";
  std::string template_name = "makehuman";
  long frame = 0;
  bool degrees = false, radians = false;
};

void run_export(const ExportArgs& a, const GlobalOptions& g) {
  const auto ext = a.out.extension().string();
  if (ext != ".obj") throw InputError(a.out.string(), "", "export writes .obj for now (glTF and the web page come later)");
  if (!a.out.parent_path().empty() && !std::filesystem::is_directory(a.out.parent_path())) {
    throw InputError(a.out.string(), "", "the output folder does not exist");
  }
  const osim::Model model = load_model(a.model, a.scale_set);
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  if (a.frame < 0 || static_cast<std::size_t>(a.frame) >= motion.frames()) {
    throw InputError(a.motion.string(), "", fmt::format("--frame {} is outside the motion (frames 0 .. {})", a.frame, motion.frames() - 1));
  }
  const fit::FittedBody body = load_or_fit(model, a.model, a.scale_set, a.fit, a.template_name, g);
  const double* q = motion.frame(static_cast<std::size_t>(a.frame));
  fit::MatrixX3dR skin;
  const std::string method = deform_frame(model, body, q, a.deform, skin);
  write_skin_obj(a.out, skin, body.triangles,
                 fmt::format("osimskin: {} at t = {:.4f} s (frame {}), {} skinning, metres, OpenSim axes", model.name,
                             motion.time[static_cast<std::size_t>(a.frame)], a.frame, method));
  say(g, fmt::format("wrote {} ({} vertices, {} skinning)", a.out.string(), skin.rows(), method));
  std::size_t meshes = 0;
  if (!a.bones.empty()) {
    std::filesystem::path data_dir;
    try {
      data_dir = resolve_data_dir(g.data_dir);
    } catch (const InputError&) {
    }
    const auto x = osim::body_transforms(model, Eigen::Map<const Eigen::VectorXd>(q, static_cast<Eigen::Index>(model.dof())));
    write_file_atomically(a.bones, [&](std::ostream& out) {
      out << "# osimskin: bone meshes of " << model.name << " posed in ground, metres\n";
      std::size_t base = 1;
      for (std::size_t b = 0; b < model.bodies.size(); ++b) {
        for (const auto& geo : model.bodies[b].geometry) {
          const auto file = io::find_geometry_file(geo.mesh_file, a.model.parent_path(), g.geometry_dirs, data_dir);
          if (!file) {
            warn(g, "bone mesh " + geo.mesh_file + " not found");
            continue;
          }
          const io::TriangleMesh mesh = io::read_mesh(*file);
          out << "o " << model.bodies[b].name << ":" << geo.mesh_file << '\n';
          for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
            const Eigen::Vector3d p = x[b].apply(geo.offset.apply(mesh.vertices.row(v).transpose().cwiseProduct(geo.scale_factors)));
            out << fmt::format("v {:.6f} {:.6f} {:.6f}\n", p.x(), p.y(), p.z());
          }
          for (Eigen::Index f = 0; f < mesh.triangles.rows(); ++f) {
            out << "f " << base + static_cast<std::size_t>(mesh.triangles(f, 0)) << ' ' << base + static_cast<std::size_t>(mesh.triangles(f, 1))
                << ' ' << base + static_cast<std::size_t>(mesh.triangles(f, 2)) << '\n';
          }
          base += static_cast<std::size_t>(mesh.vertices.rows());
          ++meshes;
        }
      }
    });
    say(g, fmt::format("wrote {} ({} bone meshes)", a.bones.string(), meshes));
  }
  if (g.json) {
    print_json({{"skin", a.out.string()}, {"vertices", skin.rows()}, {"triangles", body.triangles.rows()}, {"deform", method},
                {"frame", a.frame}, {"time", motion.time[static_cast<std::size_t>(a.frame)]},
                {"bones", a.bones.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.bones.string())}, {"bone_meshes", meshes}});
  }
}

}  // namespace

void add_export(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("export", "Write one frame's deformed skin (and posed bones) as OBJ");
  auto a = std::make_shared<ExportArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("MOTION", a->motion, "Coordinates over time (.mot/.sto)")->required();
  cmd->add_option("-o,--output", a->out, "The skin file to write (.obj)")->required();
  cmd->add_option("--frame", a->frame, "Motion row to export (0-based)")->capture_default_str();
  cmd->add_option("--fit", a->fit, "A fitted body from `osimskin fit` (else the fit runs and is cached)");
  cmd->add_option("--template", a->template_name, "Template for the fit when --fit is not given")->check(CLI::IsMember({"makehuman", "bash"}));
  cmd->add_option("--deform", a->deform, "Skinning: lbs, dqs (default) or scape")->check(CLI::IsMember({"lbs", "dqs", "scape"}));
  cmd->add_option("--bones", a->bones, "Also write the model's bone meshes posed in ground (.obj)");
  cmd->add_option("--scale-set", a->scale_set, "Apply an OpenSim ScaleSet to the model first");
  cmd->add_flag("--degrees", a->degrees, "The motion's angles are degrees, whatever its header says");
  cmd->add_flag("--radians", a->radians, "The motion's angles are radians, whatever its header says");
  cmd->callback([a, &g] { run_export(*a, g); });
}

}  // namespace osimskin::app
