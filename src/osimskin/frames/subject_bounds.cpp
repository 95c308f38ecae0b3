#include "osimskin/frames/subject_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "osimskin/frames/frame_source.hpp"

namespace osimskin::frames {

SubjectBounds subject_bounds(const osim::Model& model, const fit::FittedBody& body, const osim::Motion& motion,
                             const std::vector<double>& times, deform::Method method) {
  SubjectBounds out;
  // Twenty or so frames spread over the times bound the motion well.
  const std::size_t n = std::max<std::size_t>(times.size(), 1);
  const std::size_t step = std::max<std::size_t>(1, n / 24);
  std::vector<double> sampled;
  for (std::size_t i = 0; i < n; i += step) sampled.push_back(times.empty() ? motion.time.front() : times[i]);
  FrameOptions options;
  options.method = method == deform::Method::scape ? deform::Method::dqs : method;
  options.parts = {
      .skin = true, .normals = false, .colours = false, .paths = false, .points = false, .stage_skins = false};
  FrameSource source(model, body, motion, nullptr, std::move(sampled), options);
  Frame frame;
  float lowest = std::numeric_limits<float>::infinity();
  const auto root = static_cast<std::size_t>(root_body(model));
  for (std::size_t i = 0; i < source.frames(); ++i) {
    source.evaluate(i, frame);
    const Eigen::Vector3f r = frame.x_gb[root].translation.cast<float>();
    for (Eigen::Index v = 0; v < frame.skin.rows(); ++v) {
      const Eigen::Vector3f p = frame.skin.row(v).transpose().cast<float>();
      out.world.extend(p);
      out.around_root.extend(Eigen::Vector3f(p.x() - r.x(), p.y(), p.z() - r.z()));
      lowest = std::min(lowest, p.y());
    }
  }
  out.floor_height = std::isfinite(lowest) ? lowest : 0.0f;
  return out;
}

}  // namespace osimskin::frames
