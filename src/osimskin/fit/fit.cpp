#include "osimskin/fit/fit.hpp"
#include "osimskin/fit_sources_hash.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "osimskin/body/bash_template.hpp"
#include "osimskin/body/makehuman.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/fit/bone_containment.hpp"
#include "osimskin/fit/internal_markers.hpp"
#include "osimskin/fit/pose_fit.hpp"
#include "osimskin/fit/shape_fit.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

namespace {

using nlohmann::json;

std::filesystem::path makehuman_dir(const FitOptions& o) { return o.data_dir / "makehuman" / "makehuman" / "data"; }
std::filesystem::path bash_dir(const FitOptions& o) { return o.data_dir / "bash-model" / "data" / "baselineModel"; }

// The height of the model's skeleton: the vertical extent of its bone meshes at q.
std::optional<double> skeleton_height(const osim::Model& model, const Eigen::VectorXd& q, const BoneVertices& bones) {
  const auto x = osim::body_transforms(model, q);
  double lo = 1e300, hi = -1e300;
  bool any = false;
  for (std::size_t b = 0; b < bones.points.size(); ++b) {
    for (const Eigen::Vector3d& p : bones.points[b]) {
      const double y = x[b].apply(p).y();
      lo = std::min(lo, y);
      hi = std::max(hi, y);
      any = true;
    }
  }
  if (!any) return std::nullopt;
  return hi - lo;
}

// The markers' errors at the fitted pose: each skin marker against its virtual marker.
struct MarkerErrors {
  std::size_t count = 0;
  double rmse = 0.0, max = 0.0;
};

MarkerErrors marker_errors(const osim::Model& model, const FitResult& result) {
  MarkerErrors out;
  const auto x0 = osim::body_transforms(model, result.body.q0);
  double sum2 = 0.0;
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    if (!result.internal_markers[i].empty()) continue;
    const auto& mk = model.markers[i];
    const double err = (x0[mk.body].apply(mk.location) - result.virtual_markers[i].second).norm();
    ++out.count;
    sum2 += err * err;
    out.max = std::max(out.max, err);
  }
  out.rmse = out.count ? std::sqrt(sum2 / static_cast<double>(out.count)) : 0.0;
  return out;
}

json correction_json(const PartCorrection& c) {
  return json{{"rotation_deg", Eigen::AngleAxisd(c.rotation).angle() * 180.0 / 3.14159265358979},
              {"translation_m", json::array({c.translation.x(), c.translation.y(), c.translation.z()})},
              {"scale", 1.0 + c.scale}};
}

// The fit report, from what the steps returned.
json fit_report(const osim::Model& model, const FitResult& result, const PoseFitOutcome& outcome,
                const json& shape_report, const FitBones& bones, const BoneVertices& meshes) {
  const body::BodyTemplate& tmpl = result.fitted_template;
  const Eigen::VectorXd& q0 = result.body.q0;
  const SkinProximity skin(tmpl.vertices, tmpl.triangles);
  const auto x0 = osim::body_transforms(model, q0);
  json report;
  if (outcome.head) report["head_correction"] = correction_json(*outcome.head);
  if (outcome.feet_tried) {
    json feet = json::object();
    for (std::size_t k = 0; k < 2; ++k) {
      if (outcome.feet[k]) feet[k == 0 ? "r" : "l"] = correction_json(*outcome.feet[k]);
    }
    report["foot_correction"] = feet;
  }
  if (outcome.refinement) {
    const SkinRefinementResult& r = outcome.refinement->result;
    report["skin_refinement"] = {{"max_displacement_m", r.max_displacement},
                                 {"rms_displacement_m", r.rms_displacement},
                                 {"rounds", r.rounds},
                                 {"marker_constraints", r.marker_constraints},
                                 {"bone_constraints", r.bone_constraints},
                                 {"bone_samples", outcome.refinement->bone_samples},
                                 {"bones_inside_before", r.bones_inside_before},
                                 {"bones_inside_after", r.bones_inside_after},
                                 {"intersecting_pairs_made", r.intersecting_pairs_made},
                                 {"intersecting_pairs_left", r.intersecting_pairs_left},
                                 {"untangle_passes", r.untangle_passes},
                                 {"crossing_pairs_drawn_apart", r.crossing_pairs_before},
                                 {"crossing_pairs_left", r.crossing_pairs_after},
                                 {"seconds", outcome.refinement->seconds}};
    if (const auto& h = outcome.refinement->holdout) {
      report["skin_refinement"]["holdout"] = {{"folds", outcome.refinement->holdout_folds},
                                              {"rmse_m", (*h)[0]},
                                              {"skin_distance_min_m", (*h)[1]},
                                              {"skin_distance_max_m", (*h)[2]}};
    }
  }
  report["bone_samples"] = bones.trunk.body.size();

  json markers = json::array(), internal = json::array();
  double dmin = 1e300, dmax = -1e300;
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    const auto& mk = model.markers[i];
    const Eigen::Vector3d p = x0[mk.body].apply(mk.location);
    const double sd = skin.signed_surface_distance(p);
    if (!result.internal_markers[i].empty()) {
      internal.push_back({{"name", mk.name}, {"why", result.internal_markers[i]}, {"skin_distance_m", sd}});
      continue;
    }
    dmin = std::min(dmin, sd);
    dmax = std::max(dmax, sd);
    markers.push_back(
        {{"name", mk.name}, {"error_m", (p - result.virtual_markers[i].second).norm()}, {"skin_distance_m", sd}});
  }
  const MarkerErrors errors = marker_errors(model, result);
  json joints = json::array();
  for (const auto& c : result.correspondences) {
    const Eigen::Vector3d mp = x0[c.body].apply(c.body_point);
    joints.push_back({{"name", c.name},
                      {"joint", model.joints[c.joint].name},
                      {"distance_m", (mp - c.template_point).norm()},
                      {"model_m", json::array({mp.x(), mp.y(), mp.z()})},
                      {"template_m", json::array({c.template_point.x(), c.template_point.y(), c.template_point.z()})}});
  }
  json scales = json::object();
  for (std::size_t b = 1; b < model.bodies.size(); ++b) scales[model.bodies[b].name] = result.scaling.scale[b];
  json scales_xyz = json::object();
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const Eigen::Vector3d& s3 = result.scaling.scale3[b];
    if (s3.x() != s3.z()) scales_xyz[model.bodies[b].name] = json::array({s3.x(), s3.y(), s3.z()});
  }
  json body_map = json::object();
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    json template_bones = json::array();
    for (int i : result.map.bones_of_body[b]) template_bones.push_back(tmpl.bones[i].name);
    body_map[model.bodies[b].name] = {{"role", role_name(result.map.roles[b].role)},
                                      {"found_by", result.map.roles[b].reason},
                                      {"bones", template_bones}};
  }
  const auto box = body::bounds(tmpl);
  const auto skel = skeleton_height(model, q0, meshes);
  report["template"] = tmpl.name;
  report["trunk_bone_inside_share"] = bone_inside_share(bones.trunk, skin, x0);
  report["reposed_segments"] = outcome.reposed;
  report["hip_placement"] = {{"applied", result.hip_placement.applied},
                             {"template_width_m", result.hip_placement.template_width},
                             {"target_width_m", result.hip_placement.target_width},
                             {"moved_m", result.hip_placement.moved}};
  report["trunk_stretch"] = {{"applied", result.trunk_stretch.applied},
                             {"ratio", result.trunk_stretch.ratio},
                             {"template_hips_to_shoulders_m", result.trunk_stretch.template_length},
                             {"model_hips_to_shoulders_m", result.trunk_stretch.model_length}};
  report["model"] = model.name;
  report["markers"] = {{"count", errors.count},
                       {"rmse_m", errors.rmse},
                       {"max_m", errors.max},
                       {"skin_distance_min_m", errors.count ? dmin : 0.0},
                       {"skin_distance_max_m", errors.count ? dmax : 0.0},
                       {"per_marker", markers},
                       {"internal", internal}};
  report["joint_centers"] = joints;
  report["height_m"] = box.sizes().y();
  report["skeleton_height_m"] = skel ? json(*skel) : json(nullptr);
  report["shape"] = shape_report;
  report["scales"] = scales;
  report["scales_xyz"] = scales_xyz;  // bodies scaled apart in width (the root)
  report["body_map"] = body_map;
  report["body_map_notes"] = result.map.notes;
  report["template_mass_kg"] = body::mesh_volume(tmpl) * 1000.0;
  report["model_mass_kg"] = model.total_mass();
  json q0j = json::object();
  for (std::size_t c = 0; c < model.dof(); ++c) q0j[model.coordinates[c].name] = q0[static_cast<Eigen::Index>(c)];
  report["q0"] = q0j;
  return report;
}

}  // namespace

body::BodyTemplate load_template(const FitOptions& options) {
  if (options.template_name == "makehuman") {
    const auto cache = options.cache_dir.empty() ? body::default_cache_dir() : options.cache_dir;
    return body::instantiate(body::load_makehuman_cached(makehuman_dir(options), cache), body::ShapeParameters{});
  }
  if (options.template_name == "bash") return body::load_bash_template(bash_dir(options));
  throw InputError("", "", "unknown template \"" + options.template_name + "\" (expected makehuman or bash)");
}

const char* fit_code_stamp() { return OSIMSKIN_FIT_SOURCES_HASH; }

FitResult fit_body(const osim::Model& model, const FitOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  FitResult result;
  std::optional<body::MakeHumanAssets> assets;
  body::BodyTemplate tmpl;
  if (options.template_name == "makehuman") {
    const auto cache = options.cache_dir.empty() ? body::default_cache_dir() : options.cache_dir;
    assets = body::load_makehuman_cached(makehuman_dir(options), cache);
    tmpl = body::instantiate(*assets, body::ShapeParameters{});
  } else {
    tmpl = load_template(options);
  }
  // 1-2. Mapping and correspondences.
  result.map = map_bodies(model, tmpl);
  if (options.body_map_file) apply_body_map_overrides(result.map, model, tmpl, *options.body_map_file);
  result.correspondences = find_joint_correspondences(model, result.map, tmpl);
  if (result.correspondences.size() < 3) {
    throw InputError(model.file.string(), "",
                     fmt::format("only {} joint correspondences between the model and the {} template "
                                 "(hip, knee, ankle, lumbar, shoulder...): cannot fit",
                                 result.correspondences.size(), tmpl.name));
  }
  // The model's bone meshes, read once: the pose fit's bone samples and the skeleton's height.
  const BoneVertices meshes = load_bone_vertices(model, options.data_dir);
  const FitBones bones = sample_fit_bones(model, result.map, options, meshes);
  // 3. Shape.
  json shape_report = json::object();
  if (assets && options.fit_shape) {
    const ShapeFitOutcome s = fit_shape(*assets, model, result.correspondences);
    tmpl = body::instantiate(*assets, s.shape);
    shape_report = {{"parameters", shape_json(s.shape)},
                    {"fitted", s.fitted},
                    {"segment_length_rms_before_m", s.rms_before},
                    {"segment_length_rms_after_m", s.rms_after}};
    // Segment lengths say little of the sex of a body; the markers on the skin say more (the
    // thighs' and shoulders' girths): with enough skin markers, the female and male ends are
    // fitted too and the body whose skin the markers fit best is kept (Hamner: marker RMSE
    // 17.6 mm as fitted by lengths, 15.1 mm male; Rajagopal 16.1 / 13.7 mm).
    const std::vector<std::string> internal = internal_marker_reasons(model);
    const auto skin_markers = static_cast<std::size_t>(std::count(internal.begin(), internal.end(), std::string()));
    // The candidates are compared before the head's and feet's corrections (which move few
    // markers), and only the chosen one gets them: a third of the time.
    if (skin_markers >= 8) {
      FitOptions quick = options;
      quick.correct_head = quick.correct_feet = false;
      quick.refine_skin = false;
      quick.bone_weight = 0.0;
      const FitBones no_bones;
      auto rmse_of = [&](const body::BodyTemplate& t) {
        FitResult candidate = result;
        pose_fit(model, quick, no_bones, t, candidate);
        return marker_errors(model, candidate).rmse;
      };
      double best_rmse = rmse_of(tmpl);
      json tried = json::array({{{"gender", s.shape.gender}, {"markers_rmse_m", best_rmse}}});
      for (const double g : {0.0, 1.0}) {
        if (std::abs(g - s.shape.gender) < 0.1) continue;
        const ShapeFitOutcome sg = fit_shape(*assets, model, result.correspondences, g);
        const json report_g = {{"parameters", shape_json(sg.shape)},
                               {"fitted", sg.fitted},
                               {"segment_length_rms_before_m", sg.rms_before},
                               {"segment_length_rms_after_m", sg.rms_after}};
        const body::BodyTemplate tg = body::instantiate(*assets, sg.shape);
        const double rmse = rmse_of(tg);
        tried.push_back({{"gender", g}, {"markers_rmse_m", rmse}});
        if (rmse < best_rmse) {
          best_rmse = rmse;
          tmpl = tg;
          shape_report = report_g;
        }
      }
      shape_report["gender_tried"] = tried;
    }
  } else if (assets) {
    shape_report = {{"parameters", shape_json(body::ShapeParameters{})}, {"fitted", json::array()}};
  }
  // 4-5.
  const PoseFitOutcome outcome = pose_fit(model, options, bones, std::move(tmpl), result);
  result.report = fit_report(model, result, outcome, shape_report, bones, meshes);
  result.report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

}  // namespace osimskin::fit
