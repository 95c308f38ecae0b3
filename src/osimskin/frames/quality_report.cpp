#include "osimskin/frames/quality_report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <span>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/parse.hpp"
#include "osimskin/core/progress.hpp"
#include "osimskin/deform/quality.hpp"
#include "osimskin/frames/frame_source.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::frames {

namespace {

// Joint collapse is measured on planes perpendicular to the child bone, 9 planes 1 cm apart over
// the first 8 cm of it below the joint centre: that spans the child's side of the skin-weight
// blend zone of the fitted template at the knee and elbow (where LBS pinches) and the narrowest
// section there (the MakeHuman knee's is 5 cm below its centre). Planes above the
// centre are left out: once the joint bends they cut the parent segment obliquely and the tip of
// the joint (kneecap, olecranon) in small loops that are no section of the limb. The smallest
// plane is what a collapse shrinks.
constexpr double kJointHalfLength = 0.04;  // the window is 2 x this long
constexpr int kJointSamples = 9;
// Candy wrapper: 9 planes over the middle 80 % of the forearm (elbow to wrist centre), where a
// twist between the elbow's and the wrist's bodies is blended.
constexpr int kCandySamples = 9;
constexpr double kCandyMargin = 0.1;

bool contains_any(const std::string& lowered, std::initializer_list<const char*> words) {
  return std::any_of(words.begin(), words.end(), [&](const char* w) { return lowered.find(w) != std::string::npos; });
}

// "r", "l" or "" from a body name such as femur_r, r_femur, femur_right.
std::string side_of(const std::string& lowered) {
  const auto ends = [&](const char* t) {
    return lowered.size() >= 2 && lowered.compare(lowered.size() - 2, 2, t) == 0;
  };
  if (ends("_r") || lowered.rfind("r_", 0) == 0 || lowered.find("right") != std::string::npos) return "r";
  if (ends("_l") || lowered.rfind("l_", 0) == 0 || lowered.find("left") != std::string::npos) return "l";
  return "";
}

// A joint whose collapse is measured: its centre is the origin of `joint`'s child frame, the
// axis runs along the child bone to the centre of `distal_joint` (the next joint down the limb).
struct JointSite {
  std::string name;  // hip_r, knee_l, elbow_r, ...
  int joint = -1, distal_joint = -1;
  // The limb's skin: the triangles of the parent body's and the child's subtree's regions. Slicing
  // only these keeps the other leg, the torso and the arms out of the planes (their loops would
  // merge with the limb's at the crotch or the armpit); a plane that leaves the limb's skin gives
  // open chains, which do not count.
  MatrixX3iR triangles;
  // The planes' window starts this far down the axis from the joint centre (see below).
  double window = 0.0;
  double rest_area = 0.0, rest_offset = 0.0;  // the smallest section at the bind pose, its offset down the axis
};

MatrixX3iR limb_triangles(const osim::Model& model, const fit::FittedBody& body, const std::vector<int>& tri_body,
                          int joint) {
  const auto& j = model.joints[static_cast<std::size_t>(joint)];
  std::vector<bool> in(model.bodies.size(), false);
  in[static_cast<std::size_t>(j.parent_body)] = in[static_cast<std::size_t>(j.child_body)] = true;
  std::vector<bool> below(model.bodies.size(), false);
  below[static_cast<std::size_t>(j.child_body)] = true;
  for (const auto& jk : model.joints) {  // parents come first
    if (below[static_cast<std::size_t>(jk.parent_body)])
      below[static_cast<std::size_t>(jk.child_body)] = in[static_cast<std::size_t>(jk.child_body)] = true;
  }
  std::vector<Eigen::Index> keep;
  for (std::size_t f = 0; f < tri_body.size(); ++f) {
    if (tri_body[f] >= 0 && in[static_cast<std::size_t>(tri_body[f])]) keep.push_back(static_cast<Eigen::Index>(f));
  }
  MatrixX3iR out(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = body.triangles.row(keep[i]);
  return out;
}

// Hips, knees and elbows, found by the child body (femur, tibia, ulna: OpenSim's gait and
// full-body models) or else by the joint's name (hip, knee, elbow); the distal joint is the first
// joint below the child body whose body is the next segment's (tibia, talus/calcn/foot, hand),
// else the first joint below it. Joints with nothing below them are left out.
std::vector<JointSite> find_joint_sites(const osim::Model& model) {
  struct Role {
    const char* name;
    std::initializer_list<const char*> body, joint, distal;
  };
  const Role roles[] = {{"hip", {"femur"}, {"hip"}, {"tibia", "shank"}},
                        {"knee", {"tibia"}, {"knee"}, {"talus", "calcn", "foot"}},
                        {"elbow", {"ulna"}, {"elbow"}, {"hand"}}};
  std::vector<JointSite> sites;
  for (const auto& role : roles) {
    for (std::size_t j = 0; j < model.joints.size(); ++j) {
      const std::string child = ascii_lower(model.bodies[static_cast<std::size_t>(model.joints[j].child_body)].name);
      if (!contains_any(child, role.body) && !contains_any(ascii_lower(model.joints[j].name), role.joint)) continue;
      std::vector<bool> below(model.bodies.size(), false);
      below[static_cast<std::size_t>(model.joints[j].child_body)] = true;
      int first = -1, distal = -1;
      for (std::size_t k = j + 1; k < model.joints.size() && distal < 0; ++k) {  // parents come first
        const auto& jk = model.joints[k];
        if (!below[static_cast<std::size_t>(jk.parent_body)]) continue;
        below[static_cast<std::size_t>(jk.child_body)] = true;
        if (first < 0 && jk.parent_body == model.joints[j].child_body) first = static_cast<int>(k);
        if (contains_any(ascii_lower(model.bodies[static_cast<std::size_t>(jk.child_body)].name), role.distal))
          distal = static_cast<int>(k);
      }
      if (distal < 0) distal = first;
      if (distal < 0) continue;
      const std::string side = side_of(child);
      std::string name = std::string(role.name) + "_" + (side.empty() ? child : side);
      if (std::any_of(sites.begin(), sites.end(), [&](const JointSite& s) { return s.name == name; }))
        name = std::string(role.name) + "_" + child;
      JointSite site;
      site.name = name;
      site.joint = static_cast<int>(j);
      site.distal_joint = distal;
      sites.push_back(std::move(site));
    }
  }
  return sites;
}

// Bones that lie close under the skin, where a few millimetres of skin decide containment.
bool superficial_bone(std::string_view original) {
  const std::string name = ascii_lower(original);
  for (const char* w : {"tibia",    "fibula",  "patella", "skull",    "jaw",    "mandib",   "foot",     "calcn",
                        "talus",    "toe",     "phalan",  "hand",     "carp",   "metac",    "ulna",     "radius",
                        "clavic",   "scapula", "lunate",  "capitate", "hamate", "pisiform", "scaphoid", "trapez",
                        "triquetr", "thumb",   "finger",  "index",    "middle", "ring",     "little"}) {
    if (name.find(w) != std::string::npos) return true;
  }
  return false;
}

// The counted self-intersections, in total and per pair of regions ("femur_l/femur_r"). Fingers
// and toes touch their neighbours in every pose (and at rest: the template's toes already do), so
// pairs within one group of digits (deform/skin_contact.hpp triangle_digit_groups: the hands, one
// toes body) are not counted. `forced`: the pairs between two regions one of whose bones lie
// inside a second layer of skin (buried, per body), where the kinematics put a part's bones into
// another part.
struct SelfIntersections {
  std::size_t count = 0;
  std::size_t forced = 0;
  std::map<std::string, std::size_t> by_regions;
};
SelfIntersections count_skin_self_intersections(const osim::Model& model, const std::vector<int>& tri_body,
                                                const std::vector<int>& digits,
                                                const std::vector<std::pair<int, int>>& pairs,
                                                const std::vector<bool>& buried = {}) {
  SelfIntersections out;
  for (const auto& [f1, f2] : pairs) {
    const int d1 = digits[static_cast<std::size_t>(f1)];
    if (d1 >= 0 && d1 == digits[static_cast<std::size_t>(f2)]) continue;
    const int b1 = tri_body[static_cast<std::size_t>(f1)], b2 = tri_body[static_cast<std::size_t>(f2)];
    std::string n1 = b1 >= 0 ? model.bodies[static_cast<std::size_t>(b1)].name : "none";
    std::string n2 = b2 >= 0 ? model.bodies[static_cast<std::size_t>(b2)].name : "none";
    ++out.count;
    if (!buried.empty() &&
        ((b1 >= 0 && buried[static_cast<std::size_t>(b1)]) || (b2 >= 0 && buried[static_cast<std::size_t>(b2)]))) {
      ++out.forced;
    }
    if (n2 < n1) std::swap(n1, n2);
    ++out.by_regions[n1 + "/" + n2];
  }
  return out;
}

}  // namespace

QualityBones quality_bones(const osim::Model& model, const std::filesystem::path& model_dir,
                           const std::vector<std::filesystem::path>& geometry_dirs,
                           const std::filesystem::path& data_dir) {
  std::vector<Eigen::Vector3d> points;
  QualityBones cloud;
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {  // ground's geometry (a floor, a treadmill) is no bone
    for (const auto& geo : model.bodies[b].geometry) {
      if (!geo.visible) continue;  // hidden geometry (a phantom scapula block) is no bone
      const auto file = io::find_geometry_file(geo.mesh_file, model_dir, geometry_dirs, data_dir);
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

QualityReport quality_report(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const QualityBones& bones, const QualityOptions& options) {
  const auto say = [&](const std::string& line) {
    if (options.say) options.say(line);
  };
  const auto warn = [&](const std::string& line) {
    if (options.warn) options.warn(line);
  };
  const std::vector<std::string>& methods = options.methods;
  if (methods.empty()) throw std::invalid_argument("quality_report: no skinning method to measure");
  const double rest_volume = geometry::signed_volume(body.rest_vertices, body.triangles);
  const deform::SoleReference soles = deform::sole_reference(body);
  const std::vector<int> tri_body = deform::triangle_dominant_body(body);
  const std::vector<int> digits = deform::triangle_digit_groups(model, body);
  // The fitted skin's own self-intersections at the bind pose: what no skinning method causes.
  SelfIntersections rest_self;
  {
    std::vector<std::pair<int, int>> rest_pairs;
    geometry::count_self_intersections(body.rest_vertices, body.triangles, &rest_pairs);
    rest_self = count_skin_self_intersections(model, tri_body, digits, rest_pairs);
  }
  const int nb = static_cast<int>(model.bodies.size());
  // Regions: the bodies that dominate some skin, with a positive rest volume (an open region's
  // cone volume, see geometry/mesh_volume.hpp).
  const std::vector<double> rest_regions = geometry::region_volumes(body.rest_vertices, body.triangles, tri_body, nb);
  std::vector<int> regions;
  for (int b = 0; b < nb; ++b) {
    if (rest_regions[static_cast<std::size_t>(b)] > 0.0) regions.push_back(b);
  }
  // Joints, at the bind pose: centres and axes from the bind transforms.
  std::vector<Eigen::Vector3d> centres(model.joints.size()), rest_centres(model.joints.size());
  osim::joint_centers(model, body.bind, rest_centres);
  std::vector<JointSite> sites;
  for (JointSite site : find_joint_sites(model)) {
    const Eigen::Vector3d c = rest_centres[static_cast<std::size_t>(site.joint)];
    const Eigen::Vector3d axis = rest_centres[static_cast<std::size_t>(site.distal_joint)] - c;
    if (!(axis.norm() > 1e-6)) continue;
    site.triangles = limb_triangles(model, body, tri_body, site.joint);
    // A plane through the hip centre cuts the pelvis, not the thigh: the limb's skin closes
    // around the bone only below the crotch (8 cm down the femur in the MakeHuman fit). The window
    // starts at the first plane, in 1 cm steps down the bone, whose limb loop closes around it.
    const Eigen::Vector3d n = axis.normalized();
    for (double s = 0.0; s <= 0.5 * axis.norm(); s += 0.01) {
      if (geometry::limb_cross_section(body.rest_vertices, site.triangles, c + s * n, n).encloses_axis) {
        site.window = s;
        break;
      }
    }
    const auto cs =
        geometry::min_cross_section(body.rest_vertices, site.triangles, c + (site.window + kJointHalfLength) * n, n,
                                    kJointHalfLength, kJointSamples, true);
    if (cs.loop_count == 0 || !(cs.area > 0.0)) {
      warn(fmt::format("{}: the skin has no cross-section around {} ({}): not measured", options.model_label, site.name,
                       model.joints[static_cast<std::size_t>(site.joint)].name));
      continue;
    }
    site.rest_area = cs.area;
    site.rest_offset = site.window + kJointHalfLength + cs.offset;
    sites.push_back(site);
  }
  // Forearms: elbow centre to wrist centre (the elbow's distal joint when it leads to a hand).
  std::vector<std::size_t> forearms;  // into sites
  for (std::size_t i = 0; i < sites.size(); ++i) {
    const auto& d = model.joints[static_cast<std::size_t>(sites[i].distal_joint)];
    if (sites[i].name.rfind("elbow", 0) == 0 &&
        ascii_lower(model.bodies[static_cast<std::size_t>(d.child_body)].name).find("hand") != std::string::npos) {
      forearms.push_back(i);
    }
  }
  const auto forearm_name = [&](std::size_t i) { return "forearm" + sites[forearms[i]].name.substr(5); };
  std::vector<std::size_t> frames;
  for (std::size_t f = 0; f < motion.frames(); f += options.every) frames.push_back(f);

  MatrixX3dR bone_points(bones.local.rows(), 3);
  // The skin as each method deforms it and, for the soles, as LBS without volume correction does,
  // at the measured motion rows.
  FrameOptions skin_only;
  skin_only.parts = {
      .skin = true, .normals = false, .colours = false, .paths = false, .points = false, .stage_skins = false};
  FrameOptions reference_options = skin_only;
  reference_options.method = deform::Method::lbs;
  reference_options.volume = deform::VolumeMode::free;
  FrameSource reference = FrameSource::at_rows(model, body, motion, nullptr, frames, reference_options);
  Frame reference_frame, frame;
  const MatrixX3dR& lbs = reference_frame.skin;
  const MatrixX3dR& skin = frame.skin;
  geometry::InsideMeshTester inside;
  const deform::VolumeMode volume_mode = options.volume;
  const deform::ContactMode contact_mode = options.contact;
  nlohmann::json described = nlohmann::json::object();
  std::vector<std::uint8_t> flags(static_cast<std::size_t>(bones.local.rows()));
  std::vector<bool> buried(model.bodies.size());  // per body, per frame: bones in two layers of skin
  std::vector<std::pair<int, int>> pairs;
  // Stance: frames where LBS's lowest sole point is within 1 cm of its lowest over the motion.
  std::vector<double> lbs_sole_low(frames.size());
  nlohmann::json summary = nlohmann::json::object(), per_frame = nlohmann::json::object();
  for (const auto& method : methods) {
    nlohmann::json pf = nlohmann::json::array();
    double vol_max = 0.0, deep_min = 1.0, sup_min = 1.0, sole_max = 0.0;
    std::size_t self_max = 0, unforced_max = 0, before_contact_max = 0;
    double move_max = 0.0, hand_shift_max = 0.0;
    std::map<std::string, std::size_t> self_by_regions;  // the most in any frame, per pair of regions
    std::vector<double> sole_errors(frames.size(), 0.0);
    std::vector<double> mesh_min(bones.mesh_names.size(), 1.0);
    std::vector<double> region_max(regions.size(), 0.0),
        joint_min(sites.size(), std::numeric_limits<double>::infinity()),
        candy_min(forearms.size(), std::numeric_limits<double>::infinity());
    std::vector<std::size_t> joint_unmeasured(sites.size(), 0);
    FrameOptions method_options = skin_only;
    method_options.method = deform::parse_method(method);
    method_options.volume = volume_mode;
    method_options.contact = contact_mode;
    FrameSource source = FrameSource::at_rows(model, body, motion, nullptr, frames, method_options);
    described[method] = source.deform_description();
    Progress progress("quality " + method, frames.size(), options.progress);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      reference.evaluate(k, reference_frame);
      source.evaluate(k, frame);
      const double volume_change = std::abs(geometry::signed_volume(skin, body.triangles) / rest_volume - 1.0);
      const std::span<const RigidTransform> x = frame.x_gb;  // the frame's bodies in ground, as deformed
      const std::vector<double> vr = geometry::region_volumes(skin, body.triangles, tri_body, nb);
      nlohmann::json region_change = nlohmann::json::object();
      std::size_t worst_region = 0;
      std::vector<double> change(regions.size());
      for (std::size_t i = 0; i < regions.size(); ++i) {
        const auto r = static_cast<std::size_t>(regions[i]);
        change[i] = std::abs(vr[r] / rest_regions[r] - 1.0);
        region_max[i] = std::max(region_max[i], change[i]);
        region_change[model.bodies[r].name] = change[i];
        if (change[i] > change[worst_region]) worst_region = i;
      }
      osim::joint_centers(model, x, centres);
      nlohmann::json joint_ratio = nlohmann::json::object(), candy_ratio = nlohmann::json::object();
      for (std::size_t i = 0; i < sites.size(); ++i) {
        const Eigen::Vector3d c = centres[static_cast<std::size_t>(sites[i].joint)];
        const Eigen::Vector3d n = (centres[static_cast<std::size_t>(sites[i].distal_joint)] - c).normalized();
        const auto cs =
            geometry::min_cross_section(skin, sites[i].triangles, c + (sites[i].window + kJointHalfLength) * n, n,
                                        kJointHalfLength, kJointSamples, true);
        // No plane with a limb loop around the bone: the limb's skin is cut open there (the plane
        // leaves the limb's regions) or has crossed the bone (which bone containment reports); not
        // a measure of the section: left out, and counted.
        if (cs.loop_count == 0) {
          ++joint_unmeasured[i];
          joint_ratio[sites[i].name] = nullptr;
          continue;
        }
        const double ratio = cs.area / sites[i].rest_area;
        joint_min[i] = std::min(joint_min[i], ratio);
        joint_ratio[sites[i].name] = ratio;
      }
      for (std::size_t i = 0; i < forearms.size(); ++i) {
        const auto& site = sites[forearms[i]];
        const auto e = static_cast<std::size_t>(site.joint), w = static_cast<std::size_t>(site.distal_joint);
        const auto cw =
            geometry::candy_wrapper(body.rest_vertices, skin, site.triangles, rest_centres[e], rest_centres[w],
                                    centres[e], centres[w], kCandySamples, kCandyMargin, true);
        if (std::isnan(cw.min_ratio)) continue;
        candy_min[i] = std::min(candy_min[i], cw.min_ratio);
        candy_ratio[forearm_name(i)] = cw.min_ratio;
      }
      for (Eigen::Index i = 0; i < bones.local.rows(); ++i) {
        bone_points.row(i) =
            x[bones.body[static_cast<std::size_t>(i)]].apply(bones.local.row(i).transpose()).transpose();
      }
      inside.build(skin, body.triangles);
      // Winding numbers: 1 inside the skin, 2 where a part's skin lies inside another's too.
      std::fill(buried.begin(), buried.end(), false);
      for (Eigen::Index i = 0; i < bone_points.rows(); ++i) {
        const int w = inside.winding_number(bone_points.row(i).transpose());
        flags[static_cast<std::size_t>(i)] = w != 0;
        if (w >= 2) buried[static_cast<std::size_t>(bones.body[static_cast<std::size_t>(i)])] = true;
      }
      std::size_t deep = 0, deep_in = 0, sup = 0, sup_in = 0;
      std::vector<std::size_t> mesh_in(bones.mesh_names.size(), 0), mesh_n(bones.mesh_names.size(), 0);
      for (std::size_t i = 0; i < flags.size(); ++i) {
        ++mesh_n[static_cast<std::size_t>(bones.mesh[i])];
        mesh_in[static_cast<std::size_t>(bones.mesh[i])] += flags[i];
      }
      for (std::size_t i = 0; i < mesh_n.size(); ++i) {
        if (mesh_n[i])
          mesh_min[i] = std::min(mesh_min[i], static_cast<double>(mesh_in[i]) / static_cast<double>(mesh_n[i]));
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
      geometry::count_self_intersections(skin, body.triangles, &pairs);
      const SelfIntersections self_found = count_skin_self_intersections(model, tri_body, digits, pairs, buried);
      const std::size_t self = self_found.count;
      for (const auto& [where, n] : self_found.by_regions) self_by_regions[where] = std::max(self_by_regions[where], n);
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
      unforced_max = std::max(unforced_max, self - self_found.forced);
      const deform::SkinContactStats& contact = frame.contact;
      before_contact_max = std::max(before_contact_max, contact.pairs_before);
      move_max = std::max(move_max, contact.max_move);
      hand_shift_max = std::max(hand_shift_max, contact.max_hand_shift);
      pf.push_back({{"frame", frames[k]},
                    {"time", motion.time[frames[k]]},
                    {"volume_change", volume_change},
                    {"bone_containment", deep_fraction},
                    {"superficial_bone_containment", sup_fraction},
                    {"self_intersections", self},
                    {"self_intersections_forced", self_found.forced},
                    {"foot_sole_error_m", sole.max_abs_difference},
                    {"region_volume_change", region_change},
                    {"joint_cross_section_ratio", joint_ratio},
                    {"candy_wrapper_ratio", candy_ratio}});
      if (deform::resolves_contact(method_options.method, contact_mode))
        pf.back()["hand_shift_m"] = contact.max_hand_shift;
      if (!regions.empty()) {
        pf.back()["region_volume_change_worst"] = {
            {"body", model.bodies[static_cast<std::size_t>(regions[worst_region])].name},
            {"value", change[worst_region]}};
      }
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
    summary[method] = {{"volume_change_max", vol_max},
                       {"bone_containment_min", deep_min},
                       {"superficial_bone_containment_min", sup_min},
                       {"self_intersections_max", self_max},
                       {"foot_sole_error_max_m", sole_max},
                       {"stance_frames", stance},
                       {"frames", frames.size()}};
    summary[method]["deform"] = described[method];
    // Pairs not between a part whose bones lie in another part's skin; and, where contact runs,
    // the pairs the skinning left before it, the farthest it moved a vertex and a hand.
    summary[method]["self_intersections_unforced_max"] = unforced_max;
    if (deform::resolves_contact(method_options.method, contact_mode)) {
      summary[method]["contact"] = {{"self_intersections_before_max", before_contact_max},
                                    {"max_move_m", move_max},
                                    {"hand_shift_max_m", hand_shift_max}};
    }
    summary[method]["self_intersections_max_by_regions"] = self_by_regions;
    nlohmann::json per_mesh = nlohmann::json::object();
    for (std::size_t i = 0; i < mesh_min.size(); ++i) per_mesh[bones.mesh_names[i]] = mesh_min[i];
    summary[method]["bone_containment_min_per_mesh"] = per_mesh;
    nlohmann::json region_json = nlohmann::json::object(), joint_json = nlohmann::json::object(),
                   candy_json = nlohmann::json::object();
    std::size_t worst_region = 0, worst_joint = 0;
    for (std::size_t i = 0; i < regions.size(); ++i) {
      region_json[model.bodies[static_cast<std::size_t>(regions[i])].name] = region_max[i];
      if (region_max[i] > region_max[worst_region]) worst_region = i;
    }
    nlohmann::json unmeasured_json = nlohmann::json::object();
    for (std::size_t i = 0; i < sites.size(); ++i) {
      joint_json[sites[i].name] = std::isfinite(joint_min[i]) ? nlohmann::json(joint_min[i]) : nlohmann::json(nullptr);
      unmeasured_json[sites[i].name] = joint_unmeasured[i];
      if (joint_min[i] < joint_min[worst_joint]) worst_joint = i;
    }
    std::size_t worst_candy = 0;
    for (std::size_t i = 0; i < forearms.size(); ++i) {
      if (std::isfinite(candy_min[i])) candy_json[forearm_name(i)] = candy_min[i];
      if (candy_min[i] < candy_min[worst_candy]) worst_candy = i;
    }
    summary[method]["region_volume_change_max"] = region_json;
    summary[method]["joint_cross_section_min_ratio"] = joint_json;
    summary[method]["joint_cross_section_unmeasured_frames"] = unmeasured_json;
    summary[method]["candy_wrapper_min_ratio"] = candy_json;
    std::string extra;
    if (!regions.empty()) {
      const std::string& name = model.bodies[static_cast<std::size_t>(regions[worst_region])].name;
      summary[method]["region_volume_change_worst"] = {{"body", name}, {"value", region_max[worst_region]}};
      extra += fmt::format("region volume change worst {} {:.2f}%", name, 100 * region_max[worst_region]);
    }
    if (!sites.empty() && std::isfinite(joint_min[worst_joint])) {
      summary[method]["joint_cross_section_worst"] = {{"joint", sites[worst_joint].name},
                                                      {"value", joint_min[worst_joint]}};
      extra += fmt::format("{}joint cross-section min {:.3f} of rest ({})", extra.empty() ? "" : ", ",
                           joint_min[worst_joint], sites[worst_joint].name);
    }
    if (!forearms.empty() && std::isfinite(candy_min[worst_candy])) {
      summary[method]["candy_wrapper_worst"] = {{"forearm", forearm_name(worst_candy)},
                                                {"value", candy_min[worst_candy]}};
      extra += fmt::format(", candy wrapper min {:.3f} ({})", candy_min[worst_candy], forearm_name(worst_candy));
    }
    per_frame[method] = pf;
    say(
        fmt::format("{:>5}: volume change max {:.2f}%, deep bones inside min {:.2f}%, superficial {:.2f}%, "
                    "self-intersections max {} ({} at rest, {} outside the parts whose bones lie in another's skin), "
                    "foot sole error max {:.1f} mm ({} stance frames of {})",
                    method, 100 * vol_max, 100 * deep_min, 100 * sup_min, self_max, rest_self.count, unforced_max,
                    1e3 * sole_max, stance, frames.size()));
    if (!extra.empty()) say(fmt::format("{:>5}  {}", "", extra));
  }
  nlohmann::json joints = nlohmann::json::array(), rest_region_json = nlohmann::json::object();
  for (const auto& site : sites) {
    joints.push_back({{"name", site.name},
                      {"joint", model.joints[static_cast<std::size_t>(site.joint)].name},
                      {"towards", model.joints[static_cast<std::size_t>(site.distal_joint)].name},
                      {"window_offset_m", site.window},
                      {"rest_area_m2", site.rest_area},
                      {"rest_offset_m", site.rest_offset}});
  }
  for (int r : regions)
    rest_region_json[model.bodies[static_cast<std::size_t>(r)].name] = rest_regions[static_cast<std::size_t>(r)];
  QualityReport report;
  report.result = {{"model", model.name},
                   {"template", body.template_name},
                   {"vertices", body.vertex_count()},
                   {"triangles", body.triangle_count()},
                   {"bone_vertices", bones.local.rows()},
                   {"joints", joints},
                   {"self_intersections_rest", rest_self.count},
                   {"self_intersections_rest_by_regions", rest_self.by_regions},
                   {"cross_section",
                    {{"half_length_m", kJointHalfLength},
                     {"samples", kJointSamples},
                     {"candy_samples", kCandySamples},
                     {"candy_margin", kCandyMargin}}},
                   {"region_rest_volumes_m3", rest_region_json},
                   {"summary", summary}};
  report.per_frame = std::move(per_frame);
  return report;
}

}  // namespace osimskin::frames
