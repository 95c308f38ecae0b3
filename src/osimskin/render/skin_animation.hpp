// The stream of frames a picture or a video is made of: for each output time, the model's pose
// (coordinates interpolated by time), the deformed skin with its normals and its muscle colours
// (eq. 5 intensity through the colour ramp), the muscles' path polylines with OpenSim's colours,
// markers and joint centres. One SkinAnimation evaluates frames one at a time into a reused
// AnimationFrame, so memory does not grow with the number of frames.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/intensity.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::render {

struct AnimationOptions {
  deform::Method method = deform::Method::dqs;
  deform::VolumeMode volume = deform::VolumeMode::automatic;
  deform::ContactMode contact = deform::ContactMode::automatic;
  muscle::AreaOptions areas;
  muscle::IntensityOptions intensity;
  muscle::ColourOptions colours;
  std::vector<bool> shown_muscles;  // empty: all
};

struct AnimationFrame {
  double time = 0.0;
  std::vector<double> q;
  std::vector<RigidTransform> x_gb;          // per body
  MatrixX3dR skin;                      // V x 3
  std::vector<float> positions, normals;     // V * 3, what the renderer takes
  std::vector<float> intensity;              // V
  std::vector<float> colours;                // V * 3, sRGB
  std::vector<double> activation;            // per model muscle, [0, 1] (zero without activations)
  std::vector<Eigen::Vector3f> path_points;  // every shown muscle's active path points, in order
  std::vector<std::size_t> path_offsets;     // muscle m's points: [path_offsets[m], path_offsets[m+1])
  std::vector<char> path_point_marked;       // per path point: 1 for the model's path points, 0 on a wrap
  std::vector<Eigen::Vector3f> markers;
  std::vector<Eigen::Vector3f> joint_centres;
};

class SkinAnimation {
 public:
  // times: the output frames' times (s, non-decreasing). activations may be null (skin colour
  // only; muscle lines at rest colour).
  SkinAnimation(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                const muscle::Activations* activations, std::vector<double> times, AnimationOptions options);

  std::size_t frames() const { return times_.size(); }
  double time(std::size_t i) const { return times_[i]; }
  const std::vector<double>& times() const { return times_; }
  const muscle::ResampledActivations& activations() const { return resampled_; }
  bool has_activations() const { return has_activations_; }
  const muscle::SkinInfluence& influence() const { return influence_; }
  const AnimationOptions& options() const { return options_; }
  std::string deform_description() const { return deformer_.description(); }

  // Fills `out` for frame i (no allocation after the first call with the same `out`).
  void evaluate(std::size_t i, AnimationFrame& out);

 private:
  const osim::Model& model_;
  const fit::FittedBody& body_;
  const osim::Motion& motion_;
  std::vector<double> times_;
  AnimationOptions options_;
  deform::SkinDeformer deformer_;
  bool has_activations_ = false;
  muscle::ResampledActivations resampled_;
  muscle::SkinInfluence influence_;
  muscle::ColourRamp ramp_;
  std::vector<Eigen::Vector3d> scratch_points_, scratch_markers_, scratch_joints_;
  std::vector<char> scratch_marked_;
};

}  // namespace osimskin::render
