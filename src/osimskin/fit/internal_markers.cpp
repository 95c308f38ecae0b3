#include "osimskin/fit/internal_markers.hpp"

#include <cctype>

#include <fmt/format.h>

#include "osimskin/core/parse.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::fit {

bool joint_centre_marker_name(const std::string& name) {
  const std::string s = ascii_lower(name);
  if (s.find("jointcent") != std::string::npos || s.find("joint_cent") != std::string::npos) return true;
  for (std::size_t i = s.find("jc"); i != std::string::npos; i = s.find("jc", i + 1)) {
    if (i + 2 == s.size() || !std::isalpha(static_cast<unsigned char>(s[i + 2]))) return true;
  }
  return false;
}

std::vector<std::string> internal_marker_reasons(const osim::Model& model, double joint_tolerance) {
  std::vector<std::string> reasons(model.markers.size());
  const auto x = osim::body_transforms(model, osim::default_coordinates(model));
  std::vector<Eigen::Vector3d> markers(model.markers.size()), centres(model.joints.size());
  osim::marker_positions(model, x, markers);
  osim::joint_centers(model, x, centres);
  for (std::size_t i = 0; i < model.markers.size(); ++i) {
    const auto& mk = model.markers[i];
    if (joint_centre_marker_name(mk.name)) {
      reasons[i] = "its name says joint centre";
      continue;
    }
    double best = joint_tolerance;
    for (std::size_t j = 0; j < model.joints.size(); ++j) {
      const auto& joint = model.joints[j];
      if (joint.parent_body != mk.body && joint.child_body != mk.body) continue;
      const double d = (markers[i] - centres[j]).norm();
      if (d <= best) {
        best = d;
        reasons[i] = fmt::format("{:.1f} mm from the centre of joint {}", 1e3 * d, joint.name);
      }
    }
  }
  return reasons;
}

}  // namespace osimskin::fit
