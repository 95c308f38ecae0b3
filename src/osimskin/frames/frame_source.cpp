#include "osimskin/frames/frame_source.hpp"

#include <algorithm>
#include <stdexcept>

#include "osimskin/geometry/vertex_normals.hpp"
#include "osimskin/osim/kinematics.hpp"

namespace osimskin::frames {

std::vector<double> sample_times(double start, double end, double fps, double speed, bool end_exact) {
  std::vector<double> t = osim::frame_times(start, end, fps, speed);
  if (!end_exact) return t;
  const double step = speed / fps;
  while (!t.empty() && t.back() > end - 1e-3 * step) t.pop_back();
  t.push_back(end);
  return t;
}

void coordinates_at(const osim::Model& model, const osim::Motion& motion, double t, std::span<double> q) {
  osim::sample_motion(motion, t, q);
  // The couplers the motion's rows were built with (motion.cpp): all but an unenforced one whose
  // column the file has, in the model's order (dependency order).
  for (const auto& c : model.couplers) {
    const auto dep = static_cast<std::size_t>(c.dependent);
    const bool from_file = dep < motion.column_of.size() && motion.column_of[dep] >= 0;
    if (from_file && !c.enforced) continue;
    q[dep] = c.scale_factor * c.function->value(q[static_cast<std::size_t>(c.independents[0])]);
  }
}

FrameSource::FrameSource(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                         const muscle::Activations* activations, std::vector<double> times, FrameOptions options)
    : FrameSource(model, body, motion, activations, std::move(times), {}, std::move(options)) {}

FrameSource FrameSource::at_rows(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                                 const muscle::Activations* activations, std::vector<std::size_t> rows,
                                 FrameOptions options) {
  std::vector<double> times;
  times.reserve(rows.size());
  for (const std::size_t r : rows) {
    if (r >= motion.frames()) throw std::invalid_argument("FrameSource: a row is past the motion's end");
    times.push_back(motion.time[r]);
  }
  return FrameSource(model, body, motion, activations, std::move(times), std::move(rows), std::move(options));
}

FrameSource::FrameSource(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                         const muscle::Activations* activations, std::vector<double> times,
                         std::vector<std::size_t> rows, FrameOptions options)
    : model_(model),
      body_(body),
      motion_(motion),
      times_(std::move(times)),
      rows_(std::move(rows)),
      options_(std::move(options)) {
  const FrameParts& parts = options_.parts;
  if (parts.skin) deformer_.emplace(model, body, options_.method, options_.volume, options_.contact);
  if (parts.colours) ramp_ = muscle::colour_ramp(options_.colours);
  if (activations != nullptr) {
    has_activations_ = true;
    resampled_ = muscle::resample_activations(*activations, times_);
  } else {
    resampled_.a = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(times_.size()),
                                         static_cast<Eigen::Index>(model.muscles.size()));
  }
  if (parts.colours || parts.paths || activations != nullptr) {
    influence_ = muscle::skin_influence(model, muscle::muscle_areas(model, body, options_.areas), body.vertex_count(),
                                        options_.shown_muscles);
  }
  if (parts.stage_skins) {
    lbs_.emplace(model, body, deform::Method::lbs);
    scape_.emplace(model, body, deform::Method::scape);
    stage_skin_.resize(body.rest_vertices.rows(), 3);
  }
}

FrameSource::FrameSource(FrameSource&&) noexcept = default;
FrameSource::~FrameSource() = default;

std::string FrameSource::deform_description() const { return deformer_ ? deformer_->description() : std::string(); }

void FrameSource::pose_stage(std::optional<deform::SkinDeformer>& deformer, const Frame& frame,
                             std::vector<float>& positions, std::vector<float>& normals) {
  deformer->deform(frame.q.data(), stage_skin_);
  positions.resize(static_cast<std::size_t>(stage_skin_.size()));
  for (Eigen::Index k = 0; k < stage_skin_.size(); ++k)
    positions[static_cast<std::size_t>(k)] = static_cast<float>(stage_skin_.data()[k]);
  normals.resize(positions.size());
  geometry::vertex_normals(stage_skin_, body_.triangles, normals);
}

void FrameSource::evaluate(std::size_t i, Frame& out) {
  const FrameParts& parts = options_.parts;
  const std::size_t v = body_.vertex_count();
  out.time = times_.at(i);
  out.q.resize(model_.dof());
  if (rows_.empty()) {
    out.row.reset();
    coordinates_at(model_, motion_, out.time, out.q);
  } else {
    out.row = rows_[i];
    std::copy_n(motion_.frame(rows_[i]), model_.dof(), out.q.begin());
  }
  if (deformer_) {
    out.skin.resize(static_cast<Eigen::Index>(v), 3);
    deformer_->deform(out.q.data(), out.skin);
    const auto x = deformer_->x_gb();
    out.x_gb.assign(x.begin(), x.end());
    out.contact = deformer_->contact_stats();
    out.positions.resize(3 * v);
    for (std::size_t k = 0; k < 3 * v; ++k) out.positions[k] = static_cast<float>(out.skin.data()[k]);
    if (parts.normals) {
      out.normals.resize(3 * v);
      geometry::vertex_normals(out.skin, body_.triangles, out.normals);
    }
  } else {
    out.x_gb.resize(model_.bodies.size());
    osim::body_transforms(model_, out.q.data(), out.x_gb);
  }

  const std::size_t muscles = model_.muscles.size();
  out.activation.resize(muscles);
  for (std::size_t m = 0; m < muscles; ++m)
    out.activation[m] = resampled_.a(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(m));
  if (parts.colours) {
    out.intensity.resize(v);
    muscle::skin_intensity(influence_, out.activation, options_.intensity, out.intensity);
    out.colours.resize(3 * v);
    muscle::skin_colours(out.intensity, ramp_, out.colours);
  }

  if (parts.paths) {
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
  }

  if (parts.points) {
    scratch_markers_.resize(model_.markers.size());
    osim::marker_positions(model_, out.x_gb, scratch_markers_);
    out.markers.resize(scratch_markers_.size());
    for (std::size_t k = 0; k < scratch_markers_.size(); ++k) out.markers[k] = scratch_markers_[k].cast<float>();
    scratch_joints_.resize(model_.joints.size());
    osim::joint_centers(model_, out.x_gb, scratch_joints_);
    out.joint_centres.resize(scratch_joints_.size());
    for (std::size_t k = 0; k < scratch_joints_.size(); ++k) out.joint_centres[k] = scratch_joints_[k].cast<float>();
  }

  if (parts.stage_skins) {
    pose_stage(lbs_, out, out.lbs_positions, out.lbs_normals);
    pose_stage(scape_, out, out.scape_positions, out.scape_normals);
  }
}

}  // namespace osimskin::frames
