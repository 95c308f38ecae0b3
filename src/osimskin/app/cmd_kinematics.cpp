// `osimskin kinematics MODEL MOTION`: body, marker and joint-centre positions per frame, in the
// file formats OpenSim's BodyKinematics and PointKinematics analyses write.
#include <chrono>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::app {

namespace {

struct KinematicsArgs {
  std::filesystem::path model, motion, scale_set, bodies_out, markers_out, joints_out;
  bool origins = false;
  bool degrees = false, radians = false;
};

void run_kinematics(const KinematicsArgs& a, const GlobalOptions& g) {
  check_output_paths({{"MODEL", a.model}, {"MOTION", a.motion}, {"--scale-set", a.scale_set}},
                     {{"--bodies", a.bodies_out}, {"--markers", a.markers_out}, {"--joint-centers", a.joints_out}});
  const auto t0 = std::chrono::steady_clock::now();
  const osim::Model model = load_model(a.model, a.scale_set);
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  const std::size_t frames = motion.frames();
  const std::size_t nb = model.bodies.size();

  const bool want_bodies = !a.bodies_out.empty(), want_markers = !a.markers_out.empty(),
             want_joints = !a.joints_out.empty();
  io::Table bodies = body_kinematics_table(model, want_bodies ? frames : 0), markers, joints;
  const std::string model_label = model.name.empty() ? "model" : model.name;
  markers.name = "MarkerPositions";
  markers.header_in_degrees = false;
  joints.name = "JointCenters";
  joints.header_in_degrees = false;
  for (const auto& m : model.markers) {
    for (const char* s : {"_tx", "_ty", "_tz"}) markers.labels.push_back(m.name + s);
  }
  for (const auto& j : model.joints) {
    for (const char* s : {"_X", "_Y", "_Z"}) joints.labels.push_back(j.name + s);
  }
  if (want_markers)
    markers.values.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(markers.labels.size()));
  if (want_joints)
    joints.values.resize(static_cast<Eigen::Index>(frames), static_cast<Eigen::Index>(joints.labels.size()));

  std::vector<RigidTransform> x(nb);
  std::vector<Eigen::Vector3d> marker_pos(model.markers.size()), joint_pos(model.joints.size());
  Progress progress("kinematics", frames, !g.quiet && !g.json);
  for (std::size_t f = 0; f < frames; ++f) {
    osim::body_transforms(model, motion.frame(f), x);
    const auto row = static_cast<Eigen::Index>(f);
    if (want_bodies) set_body_kinematics_row(model, x, a.origins, bodies, row);
    if (want_markers) {
      osim::marker_positions(model, x, marker_pos);
      for (std::size_t m = 0; m < marker_pos.size(); ++m) {
        markers.values.block<1, 3>(row, static_cast<Eigen::Index>(3 * m)) = marker_pos[m].transpose();
      }
    }
    if (want_joints) {
      osim::joint_centers(model, x, joint_pos);
      for (std::size_t j = 0; j < joint_pos.size(); ++j) {
        joints.values.block<1, 3>(row, static_cast<Eigen::Index>(3 * j)) = joint_pos[j].transpose();
      }
    }
    progress.update(f + 1);
  }
  progress.finish();
  nlohmann::json outputs = nlohmann::json::object();
  auto write = [&](io::Table& t, const std::filesystem::path& out, const char* key) {
    t.time = motion.time;
    io::write_storage(out, t);
    outputs[key] = out.string();
    say(g, fmt::format("wrote {} ({} rows, {} columns)", out.string(), t.rows(), t.labels.size()));
  };
  if (want_bodies) write(bodies, a.bodies_out, "bodies");
  if (want_markers) write(markers, a.markers_out, "markers");
  if (want_joints) write(joints, a.joints_out, "joint_centers");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (g.json) {
    print_json({{"model", model_label},
                {"frames", frames},
                {"bodies", nb},
                {"coordinates", model.dof()},
                {"in_degrees", motion.in_degrees},
                {"units_decision", motion.units_decision},
                {"missing_coordinates", motion.missing_coordinates},
                {"coupled_filled", motion.coupled_filled},
                {"unmatched_columns", motion.unmatched_columns},
                {"positions", a.origins ? "origin" : "mass_center"},
                {"outputs", outputs},
                {"seconds", seconds}});
  } else if (!want_bodies && !want_markers && !want_joints) {
    say(g, fmt::format("{} frames of {} computed (no output asked: use --bodies, --markers or --joint-centers)", frames,
                       model_label));
  }
}

}  // namespace

void add_kinematics(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("kinematics", "Body, marker and joint-centre positions of a model over a motion");
  auto a = std::make_shared<KinematicsArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("MOTION", a->motion, "Coordinates over time (.mot/.sto)")->required();
  cmd->add_option("--scale-set", a->scale_set, "Apply an OpenSim ScaleSet (*_scaleSet_applied.xml) to the model first");
  cmd->add_option("--bodies", a->bodies_out,
                  "Write BodyKinematics positions: <body>_X/_Y/_Z (m), _Ox/_Oy/_Oz (body-fixed XYZ, deg)");
  cmd->add_flag("--origins", a->origins, "With --bodies: body origins instead of mass centres");
  cmd->add_option("--markers", a->markers_out, "Write marker positions in ground: <marker>_tx/_ty/_tz (m)");
  cmd->add_option("--joint-centers", a->joints_out, "Write joint centres in ground: <joint>_X/_Y/_Z (m)");
  cmd->add_flag("--degrees", a->degrees, "The motion's angles are degrees, whatever its header says");
  cmd->add_flag("--radians", a->radians, "The motion's angles are radians, whatever its header says");
  cmd->callback([a, &g] { run_kinematics(*a, g); });
}

}  // namespace osimskin::app
