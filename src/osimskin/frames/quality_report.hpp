// How well a skinning method keeps the body over a motion, measured per motion row (every
// `every`-th) on the skin a FrameSource deforms: whole-body and per-body-region volume against
// the rest pose, the fraction of the model's bone-mesh vertices inside the skin (deep bones and
// bones close under the skin apart), the smallest cross-section around hips, knees and elbows
// and the candy-wrapper loss along the forearms against the rest pose, self-intersections of
// the skin (outside the hands and toes), and the foot soles' height against LBS during stance.
// The measures are deform/quality.hpp's; this unit chooses where they are taken and gathers
// them into `osimskin quality`'s JSON.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::frames {

// The model's visible bone-mesh vertices (ground's geometry left out), in their bodies' frames.
struct QualityBones {
  std::vector<int> body;          // per vertex
  MatrixX3dR local;               // N x 3, m, in the body frame
  std::vector<bool> superficial;  // per vertex: a bone close under the skin (shin, skull, hands, feet)
  std::vector<int> mesh;          // per vertex: index into mesh_names
  std::vector<std::string> mesh_names;
};

// Reads the bone meshes (io::find_geometry_file: beside the model, then geometry_dirs, then
// data_dir); meshes not found are left out.
QualityBones quality_bones(const osim::Model& model, const std::filesystem::path& model_dir,
                           const std::vector<std::filesystem::path>& geometry_dirs,
                           const std::filesystem::path& data_dir);

struct QualityOptions {
  std::vector<std::string> methods = {"lbs", "dqs", "scape"};  // deform::parse_method names, the summary's keys
  deform::VolumeMode volume = deform::VolumeMode::automatic;
  deform::ContactMode contact = deform::ContactMode::automatic;
  std::size_t every = 10;                             // measure every N-th motion row (>= 1)
  std::string model_label;                            // names the model in warnings
  bool progress = false;                              // a progress bar per method
  std::function<void(const std::string&)> say, warn;  // the summary lines, per method; what was not measured
};

struct QualityReport {
  // model, template, vertices, triangles, bone_vertices, joints, self_intersections_rest(_by_regions),
  // cross_section, region_rest_volumes_m3, summary (per method).
  nlohmann::json result;
  nlohmann::json per_frame;  // per method: an array of the measured rows' figures
};

QualityReport quality_report(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const QualityBones& bones, const QualityOptions& options);

}  // namespace osimskin::frames
