// Joint-centre correspondences between an OpenSim model and a body template: the template's
// hip, knee, ankle, toe, lumbar, neck, shoulder, elbow and wrist joints against the model's
// joints that connect bodies of the same roles. With the model's markers carried onto the skin,
// these play the role of the paper's hand-placed markers (step 1 of src/osimskin/README.md).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/body/template.hpp"
#include "osimskin/fit/body_map.hpp"
#include "osimskin/osim/model.hpp"

namespace osimskin::fit {

struct JointCorrespondence {
  std::string name;  // anatomical name: "hip_r", "knee_l", "lumbar", ...
  int joint = -1;    // model joint index (its child frame origin is the model's centre)
  int body = -1;     // the model body the centre is fixed in (the joint's child body)
  Eigen::Vector3d body_point = Eigen::Vector3d::Zero();      // the centre in that body's frame
  Eigen::Vector3d template_point = Eigen::Vector3d::Zero();  // the template's joint, m
  std::vector<int> template_bones;                           // bones whose heads define template_point (mean)
};

// One correspondence per model joint whose parent and child roles form a known anatomical joint
// and whose child role's bones exist in the template.
std::vector<JointCorrespondence> find_joint_correspondences(const osim::Model& model, const BodyMap& map,
                                                            const body::BodyTemplate& tmpl);

// Recomputes template_point of each correspondence from the template's current bone heads
// (after a shape change or scaling).
void update_template_points(std::vector<JointCorrespondence>& c, const body::BodyTemplate& tmpl);

}  // namespace osimskin::fit
