// `osimskin quality MODEL MOTION`: how well each skinning method keeps the body, measured per
// frame: whole-body volume against the rest pose, the fraction of the model's bone-mesh vertices
// inside the skin (deep bones and bones close under the skin apart), self-intersections of the
// skin (outside the hands), and the foot soles' height against LBS during stance.
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "osimskin/app/app.hpp"
#include "osimskin/app/common.hpp"
#include "osimskin/core/atomic_file.hpp"
#include "osimskin/core/data_dir.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/dual_quaternion_skinning.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/quality.hpp"
#include "osimskin/deform/scape_deformer.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::app {

namespace {

struct QualityArgs {
  std::filesystem::path model, motion, scale_set, fit, out;
  std::string deform = "all";
  std::string template_name = "makehuman";
  int every = 10;
  bool degrees = false, radians = false;
};

// Bones that lie close under the skin, where a few millimetres of skin decide containment.
bool superficial_bone(std::string name) {
  for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* w : {"tibia", "fibula", "patella", "skull", "jaw", "mandib", "foot", "calcn", "talus", "toe", "phalan",
                        "hand", "carp", "metac", "ulna", "radius", "clavic", "scapula", "lunate", "capitate", "hamate",
                        "pisiform", "scaphoid", "trapez", "triquetr", "thumb", "finger", "indexm", "middle", "ring", "little"}) {
    if (name.find(w) != std::string::npos) return true;
  }
  return false;
}

bool hand_body(const std::string& name) {
  return name.find("hand") != std::string::npos || name.find("finger") != std::string::npos;
}

struct BoneCloud {
  std::vector<int> body;
  fit::MatrixX3dR local;  // in the body frame
  std::vector<bool> superficial;
  std::vector<int> mesh;             // per vertex: index into mesh_names
  std::vector<std::string> mesh_names;
};

BoneCloud load_bones(const osim::Model& model, const std::filesystem::path& model_file, const GlobalOptions& g) {
  std::filesystem::path data_dir;
  try {
    data_dir = resolve_data_dir(g.data_dir);
  } catch (const InputError&) {
  }
  std::vector<Eigen::Vector3d> points;
  BoneCloud cloud;
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {  // ground's geometry (a floor, a treadmill) is no bone
    for (const auto& geo : model.bodies[b].geometry) {
      const auto file = io::find_geometry_file(geo.mesh_file, model_file.parent_path(), g.geometry_dirs, data_dir);
      if (!file) continue;
      const io::TriangleMesh mesh = io::read_mesh(*file);
      const bool sup = superficial_bone(geo.mesh_file);
      cloud.mesh_names.push_back(geo.mesh_file);
      for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
        cloud.mesh.push_back(static_cast<int>(cloud.mesh_names.size()) - 1);
        points.push_back(geo.offset.apply(mesh.vertices.row(v).transpose().cwiseProduct(geo.scale_factors)));
        cloud.body.push_back(static_cast<int>(b));
        cloud.superficial.push_back(sup);
      }
    }
  }
  cloud.local.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) cloud.local.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  return cloud;
}

void run_quality(const QualityArgs& a, const GlobalOptions& g) {
  const auto t0 = std::chrono::steady_clock::now();
  if (a.every < 1) throw InputError("", "", "--every must be at least 1");
  const osim::Model model = load_model(a.model, a.scale_set);
  const osim::Motion motion = load_motion(model, a.motion, a.degrees, a.radians, g);
  const fit::FittedBody body = load_or_fit(model, a.model, a.scale_set, a.fit, a.template_name, g);
  const BoneCloud bones = load_bones(model, a.model, g);
  const std::vector<std::string> methods =
      a.deform == "all" ? std::vector<std::string>{"lbs", "dqs", "scape"} : std::vector<std::string>{a.deform};
  const auto inv = deform::inverse_bind(body.bind);
  const double rest_volume = deform::signed_volume(body.rest_vertices, body.triangles);
  const deform::SoleReference soles = deform::sole_reference(body);
  const std::vector<int> tri_body = deform::triangle_dominant_body(body);
  std::vector<std::size_t> frames;
  for (std::size_t f = 0; f < motion.frames(); f += static_cast<std::size_t>(a.every)) frames.push_back(f);

  const auto nv = body.rest_vertices.rows();
  fit::MatrixX3dR lbs(nv, 3), skin(nv, 3), bone_points(bones.local.rows(), 3);
  std::vector<RigidTransform> m(model.bodies.size());
  std::vector<deform::DualQuaternion> dq(model.bodies.size());
  deform::ScapeDeformer scape(body);
  deform::InsideMeshTester inside;
  std::vector<std::uint8_t> flags(static_cast<std::size_t>(bones.local.rows()));
  std::vector<std::pair<int, int>> pairs;
  // Stance: frames where LBS's lowest sole point is within 1 cm of its lowest over the motion.
  std::vector<double> lbs_sole_low(frames.size());
  nlohmann::json summary = nlohmann::json::object(), per_frame = nlohmann::json::object();
  for (const auto& method : methods) {
    nlohmann::json pf = nlohmann::json::array();
    double vol_max = 0.0, deep_min = 1.0, sup_min = 1.0, sole_max = 0.0;
    std::size_t self_max = 0;
    std::vector<double> sole_errors(frames.size(), 0.0);
    std::vector<double> mesh_min(bones.mesh_names.size(), 1.0);
    Progress progress("quality " + method, frames.size(), !g.quiet && !g.json);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const double* q = motion.frame(frames[k]);
      deform::bone_transforms(model, q, inv, m);
      deform::linear_blend_skinning(body, m, lbs);
      if (method == "lbs") {
        skin = lbs;
      } else if (method == "dqs") {
        deform::bone_dual_quaternions(m, dq);
        deform::dual_quaternion_skinning(body, dq, skin);
      } else {
        scape.deform(lbs, m, skin);
      }
      const double volume_change = std::abs(deform::signed_volume(skin, body.triangles) / rest_volume - 1.0);
      const auto x = osim::body_transforms(model, Eigen::Map<const Eigen::VectorXd>(q, static_cast<Eigen::Index>(model.dof())));
      for (Eigen::Index i = 0; i < bones.local.rows(); ++i) {
        bone_points.row(i) = x[bones.body[static_cast<std::size_t>(i)]].apply(bones.local.row(i).transpose()).transpose();
      }
      inside.build(skin, body.triangles);
      inside.classify(bone_points, flags);
      std::size_t deep = 0, deep_in = 0, sup = 0, sup_in = 0;
      std::vector<std::size_t> mesh_in(bones.mesh_names.size(), 0), mesh_n(bones.mesh_names.size(), 0);
      for (std::size_t i = 0; i < flags.size(); ++i) {
        ++mesh_n[static_cast<std::size_t>(bones.mesh[i])];
        mesh_in[static_cast<std::size_t>(bones.mesh[i])] += flags[i];
      }
      for (std::size_t i = 0; i < mesh_n.size(); ++i) {
        if (mesh_n[i]) mesh_min[i] = std::min(mesh_min[i], static_cast<double>(mesh_in[i]) / static_cast<double>(mesh_n[i]));
      }
      for (std::size_t i = 0; i < flags.size(); ++i) {
        if (bones.superficial[i]) {
          ++sup;
          sup_in += flags[i];
        } else {
          ++deep;
          deep_in += flags[i];
        }
      }
      deform::count_self_intersections(skin, body.triangles, &pairs);
      std::size_t self = 0;
      for (const auto& [f1, f2] : pairs) {
        if (!(hand_body(model.bodies[tri_body[f1]].name) && hand_body(model.bodies[tri_body[f2]].name))) ++self;
      }
      const auto sole = deform::sole_height_error(soles, skin, lbs);
      double low = 1e300;
      for (int v : soles.foot_vertices) low = std::min(low, lbs(v, 1));
      if (method == methods.front()) lbs_sole_low[k] = low;
      sole_errors[k] = sole.max_abs_difference;
      const double deep_fraction = deep ? static_cast<double>(deep_in) / static_cast<double>(deep) : 1.0;
      const double sup_fraction = sup ? static_cast<double>(sup_in) / static_cast<double>(sup) : 1.0;
      vol_max = std::max(vol_max, volume_change);
      deep_min = std::min(deep_min, deep_fraction);
      sup_min = std::min(sup_min, sup_fraction);
      self_max = std::max(self_max, self);
      pf.push_back({{"frame", frames[k]}, {"time", motion.time[frames[k]]}, {"volume_change", volume_change},
                    {"bone_containment", deep_fraction}, {"superficial_bone_containment", sup_fraction},
                    {"self_intersections", self}, {"foot_sole_error_m", sole.max_abs_difference}});
      progress.update(k + 1);
    }
    progress.finish();
    const double lowest = *std::min_element(lbs_sole_low.begin(), lbs_sole_low.end());
    std::size_t stance = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      if (lbs_sole_low[k] <= lowest + 0.01) {
        sole_max = std::max(sole_max, sole_errors[k]);
        ++stance;
      }
    }
    summary[method] = {{"volume_change_max", vol_max}, {"bone_containment_min", deep_min},
                       {"superficial_bone_containment_min", sup_min}, {"self_intersections_max", self_max},
                       {"foot_sole_error_max_m", sole_max}, {"stance_frames", stance}, {"frames", frames.size()}};
    if (method == "scape") summary[method]["source"] = scape.source_name();
    nlohmann::json per_mesh = nlohmann::json::object();
    for (std::size_t i = 0; i < mesh_min.size(); ++i) per_mesh[bones.mesh_names[i]] = mesh_min[i];
    summary[method]["bone_containment_min_per_mesh"] = per_mesh;
    per_frame[method] = pf;
    say(g, fmt::format("{:>5}: volume change max {:.2f}%, deep bones inside min {:.2f}%, superficial {:.2f}%, "
                       "self-intersections max {}, foot sole error max {:.1f} mm ({} stance frames of {})",
                       method, 100 * vol_max, 100 * deep_min, 100 * sup_min, self_max, 1e3 * sole_max, stance, frames.size()));
  }
  const nlohmann::json result{{"model", model.name}, {"motion", a.motion.string()}, {"template", body.template_name},
                              {"bone_vertices", bones.local.rows()}, {"summary", summary},
                              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  if (!a.out.empty()) {
    nlohmann::json full = result;
    full["per_frame"] = per_frame;
    write_file_atomically(a.out, [&](std::ostream& out) { out << full.dump(1) << '\n'; });
  }
  if (g.json) {
    nlohmann::json j = result;
    // The flat fields, for the first method asked for.
    for (const char* key : {"volume_change_max", "bone_containment_min", "self_intersections_max", "foot_sole_error_max_m"}) {
      j[key] = summary[methods.front()][key];
    }
    j["per_frame"] = per_frame[methods.front()];
    print_json(j);
  }
}

}  // namespace

void add_quality(CLI::App& app, GlobalOptions& g) {
  auto* cmd = app.add_subcommand("quality", "Measure how each skinning method keeps the body over a motion");
  auto a = std::make_shared<QualityArgs>();
  cmd->add_option("MODEL", a->model, "OpenSim model (.osim)")->required();
  cmd->add_option("MOTION", a->motion, "Coordinates over time (.mot/.sto)")->required();
  cmd->add_option("--fit", a->fit, "A fitted body from `osimskin fit` (else the fit runs and is cached)");
  cmd->add_option("--template", a->template_name, "Template for the fit when --fit is not given")->check(CLI::IsMember({"makehuman", "bash"}));
  cmd->add_option("--deform", a->deform, "lbs, dqs, scape or all (default)")->check(CLI::IsMember({"lbs", "dqs", "scape", "all"}));
  cmd->add_option("--every", a->every, "Measure every N-th frame")->capture_default_str();
  cmd->add_option("-o,--output", a->out, "Write the per-frame figures of every method (JSON)");
  cmd->add_option("--scale-set", a->scale_set, "Apply an OpenSim ScaleSet to the model first");
  cmd->add_flag("--degrees", a->degrees, "The motion's angles are degrees, whatever its header says");
  cmd->add_flag("--radians", a->radians, "The motion's angles are radians, whatever its header says");
  cmd->callback([a, &g] { run_quality(*a, g); });
}

}  // namespace osimskin::app
