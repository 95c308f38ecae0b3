// The one path from a model and a motion to what a frame shows, for every consumer (render,
// export, quality, the viewer, the demo): model + motion + fit + activations + options ->
// frames on demand, each holding the coordinates q, the bodies' transforms, the deformed skin
// (and, when asked, the LBS and SCAPE skins of the stages layout), the muscles' path points,
// their activations and the skin's intensity and colours. Nothing else in the library deforms
// the skin.
//
// A FrameSource evaluates frames one at a time into a reused Frame, so memory does not grow
// with the number of frames. The frames are a list of motion times (coordinates interpolated
// between the motion's rows, dependent coordinates from their couplers, as OpenSim's assembly
// leaves them) or of motion rows (the rows' coordinates as read).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "osimskin/core/rigid_transform.hpp"
#include "osimskin/deform/skin_contact.hpp"
#include "osimskin/deform/skin_deformer.hpp"
#include "osimskin/fit/fitted_body.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/intensity.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"

namespace osimskin::frames {

// The body the first joint moves (the pelvis of a gait model): what a following camera follows.
inline int root_body(const osim::Model& model) { return model.joints.empty() ? 0 : model.joints.front().child_body; }

// The one time sampler: motion times from `start` to `end` at `fps` output frames per second,
// the motion advancing `speed` times faster than real time (osim::frame_times' grid: frame k at
// start + k * speed / fps). With `end_exact`, grid times within a thousandth of a step of `end`
// are dropped and the last time is `end` itself, so the frames span the whole range (the glTF
// export's animation ends where the range does).
std::vector<double> sample_times(double start, double end, double fps, double speed = 1.0, bool end_exact = false);

// The coordinates at motion time t into q (model.dof() values): linear between the two rows
// around t (osim::sample_motion), then every dependent coordinate that the motion's rows take
// from their coupler computed from it again, as OpenSim's assembly does in every frame (a
// nonlinear coupler is not linear between rows). At a row's own time this is the row. No
// allocation.
void coordinates_at(const osim::Model& model, const osim::Motion& motion, double t, std::span<double> q);

// What each frame holds beyond q and the bodies' transforms, so that a consumer pays only for
// what it uses.
struct FrameParts {
  bool skin = true;          // the deformed skin (V x 3 doubles) and its float copy for the renderer
  bool normals = true;       // the skin's vertex normals (with skin)
  bool colours = true;       // the skin's intensity and colours
  bool paths = true;         // the shown muscles' path points
  bool points = true;        // markers and joint centres
  bool stage_skins = false;  // the LBS and SCAPE skins (render's stages layout), with normals
};

struct FrameOptions {
  deform::Method method = deform::Method::dqs;
  deform::VolumeMode volume = deform::VolumeMode::automatic;
  deform::ContactMode contact = deform::ContactMode::automatic;
  muscle::AreaOptions areas;
  muscle::IntensityOptions intensity;
  muscle::ColourOptions colours;
  std::vector<bool> shown_muscles;  // empty: all
  FrameParts parts;
};

struct Frame {
  double time = 0.0;                         // motion time, s
  std::optional<std::size_t> row;            // the motion row shown, when the frames are rows
  std::vector<double> q;                     // model.dof(), radians and metres
  std::vector<RigidTransform> x_gb;          // per body, in ground
  MatrixX3dR skin;                           // V x 3, m (parts.skin)
  std::vector<float> positions, normals;     // V * 3, what the renderer takes
  deform::SkinContactStats contact;          // what contact resolution did to this frame's skin
  std::vector<float> intensity;              // V (parts.colours)
  std::vector<float> colours;                // V * 3, sRGB (parts.colours)
  std::vector<double> activation;            // per model muscle, [0, 1] (zero without activations)
  std::vector<Eigen::Vector3f> path_points;  // every shown muscle's active path points, in order
  std::vector<std::size_t> path_offsets;     // muscle m's points: [path_offsets[m], path_offsets[m+1])
  std::vector<char> path_point_marked;       // per path point: 1 for the model's path points, 0 on a wrap
  std::vector<Eigen::Vector3f> markers;
  std::vector<Eigen::Vector3f> joint_centres;
  // parts.stage_skins: the skin posed by LBS and by SCAPE (V * 3 floats each, with normals).
  std::vector<float> lbs_positions, lbs_normals, scape_positions, scape_normals;
};

class FrameSource {
 public:
  // Frames at motion times (s, non-decreasing). activations may be null (skin colour only;
  // muscle lines at rest colour). model, body, motion and activations must outlive the source.
  FrameSource(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
              const muscle::Activations* activations, std::vector<double> times, FrameOptions options);
  // Frames at motion rows (each < motion.frames()).
  static FrameSource at_rows(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const muscle::Activations* activations, std::vector<std::size_t> rows,
                             FrameOptions options);
  FrameSource(FrameSource&&) noexcept;
  ~FrameSource();

  std::size_t frames() const { return times_.size(); }
  double time(std::size_t i) const { return times_[i]; }
  const std::vector<double>& times() const { return times_; }
  const muscle::ResampledActivations& activations() const { return resampled_; }
  bool has_activations() const { return has_activations_; }
  // The skin's muscle influences (with parts.colours or activations).
  const muscle::SkinInfluence& influence() const { return influence_; }
  const FrameOptions& options() const { return options_; }
  const osim::Model& model() const { return model_; }
  const fit::FittedBody& body() const { return body_; }
  // The skinning as run (deform::SkinDeformer::description); "" without parts.skin.
  std::string deform_description() const;

  // Fills `out` for frame i (no allocation after the first call with the same `out`).
  void evaluate(std::size_t i, Frame& out);

 private:
  FrameSource(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
              const muscle::Activations* activations, std::vector<double> times, std::vector<std::size_t> rows,
              FrameOptions options);
  void pose_stage(std::optional<deform::SkinDeformer>& deformer, const Frame& frame, std::vector<float>& positions,
                  std::vector<float>& normals);

  const osim::Model& model_;
  const fit::FittedBody& body_;
  const osim::Motion& motion_;
  std::vector<double> times_;
  std::vector<std::size_t> rows_;  // empty: frames by time
  FrameOptions options_;
  std::optional<deform::SkinDeformer> deformer_, lbs_, scape_;
  bool has_activations_ = false;
  muscle::ResampledActivations resampled_;
  muscle::SkinInfluence influence_;
  muscle::ColourRamp ramp_;
  MatrixX3dR stage_skin_;
  std::vector<Eigen::Vector3d> scratch_points_, scratch_markers_, scratch_joints_;
  std::vector<char> scratch_marked_;
};

}  // namespace osimskin::frames
