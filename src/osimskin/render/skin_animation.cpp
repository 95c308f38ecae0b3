#include "osimskin/render/skin_animation.hpp"

#include "osimskin/geometry/vertex_normals.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::render {

SkinAnimation::SkinAnimation(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const muscle::Activations* activations, std::vector<double> times, AnimationOptions options)
    : model_(model),
      body_(body),
      motion_(motion),
      times_(std::move(times)),
      options_(std::move(options)),
      deformer_(model, body, options_.method, options_.volume, options_.contact),
      ramp_(muscle::colour_ramp(options_.colours)) {
  if (activations != nullptr) {
    has_activations_ = true;
    resampled_ = muscle::resample_activations(*activations, times_);
  } else {
    resampled_.a = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(times_.size()), static_cast<Eigen::Index>(model.muscles.size()));
  }
  influence_ = muscle::skin_influence(model, muscle::muscle_areas(model, body, options_.areas), body.vertex_count(),
                                      options_.shown_muscles);
}

void SkinAnimation::evaluate(std::size_t i, AnimationFrame& out) {
  const std::size_t v = body_.vertex_count();
  out.time = times_.at(i);
  out.q.resize(model_.dof());
  osim::sample_motion(motion_, out.time, out.q);
  out.skin.resize(static_cast<Eigen::Index>(v), 3);
  deformer_.deform(out.q.data(), out.skin);
  const auto x = deformer_.x_gb();
  out.x_gb.assign(x.begin(), x.end());
  out.positions.resize(3 * v);
  for (std::size_t k = 0; k < 3 * v; ++k) out.positions[k] = static_cast<float>(out.skin.data()[k]);
  out.normals.resize(3 * v);
  geometry::vertex_normals(out.skin, body_.triangles, out.normals);

  const std::size_t muscles = model_.muscles.size();
  out.activation.resize(muscles);
  for (std::size_t m = 0; m < muscles; ++m) out.activation[m] = resampled_.a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(m));
  out.intensity.resize(v);
  muscle::skin_intensity(influence_, out.activation, options_.intensity, out.intensity);
  out.colours.resize(3 * v);
  muscle::skin_colours(out.intensity, ramp_, out.colours);

  out.path_points.clear();
  out.path_point_marked.clear();
  out.path_offsets.assign(muscles + 1, 0);
  for (std::size_t m = 0; m < muscles; ++m) {
    out.path_offsets[m] = out.path_points.size();
    if (!influence_.shown.empty() && !influence_.shown[m]) continue;
    osim::muscle_path_points(model_, model_.muscles[m], out.q.data(), out.x_gb, scratch_points_, &scratch_marked_);
    for (const auto& p : scratch_points_) out.path_points.push_back(p.cast<float>());
    out.path_point_marked.insert(out.path_point_marked.end(), scratch_marked_.begin(), scratch_marked_.end());
  }
  out.path_offsets[muscles] = out.path_points.size();

  scratch_markers_.resize(model_.markers.size());
  osim::marker_positions(model_, out.x_gb, scratch_markers_);
  out.markers.resize(scratch_markers_.size());
  for (std::size_t k = 0; k < scratch_markers_.size(); ++k) out.markers[k] = scratch_markers_[k].cast<float>();
  scratch_joints_.resize(model_.joints.size());
  osim::joint_centers(model_, out.x_gb, scratch_joints_);
  out.joint_centres.resize(scratch_joints_.size());
  for (std::size_t k = 0; k < scratch_joints_.size(); ++k) out.joint_centres[k] = scratch_joints_[k].cast<float>();
}

}  // namespace osimskin::render
