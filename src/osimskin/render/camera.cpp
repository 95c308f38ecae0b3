#include "osimskin/render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"

namespace osimskin::render {

namespace {
constexpr float kDegrees = std::numbers::pi_v<float> / 180.0f;
}

Eigen::Matrix4f view_matrix(const Camera& c) {
  const Eigen::Vector3f f = (c.target - c.eye).normalized();
  Eigen::Vector3f s = f.cross(c.up);
  if (s.squaredNorm() < 1e-12f) s = f.cross(Eigen::Vector3f::UnitX());  // looking along up
  s.normalize();
  const Eigen::Vector3f u = s.cross(f);
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(c.eye);
  m(1, 3) = -u.dot(c.eye);
  m(2, 3) = f.dot(c.eye);
  return m;
}

Eigen::Matrix4f projection_matrix(const Camera& c, float aspect) {
  const float t = 1.0f / std::tan(0.5f * c.fov_y_degrees * kDegrees);
  const float n = c.near_plane, f = c.far_plane;
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = t / aspect;
  p(1, 1) = t;
  p(2, 2) = (f + n) / (n - f);
  p(2, 3) = 2.0f * f * n / (n - f);
  p(3, 2) = -1.0f;
  return p;
}

CameraSpec parse_camera_spec(std::string_view text) {
  CameraSpec s;
  const std::string t(trim(text));
  using K = CameraSpec::Kind;
  if (t == "front") s.kind = K::front;
  else if (t == "side") s.kind = K::side;
  else if (t == "back") s.kind = K::back;
  else if (t == "top") s.kind = K::top;
  else if (t == "follow") s.kind = K::follow;
  else {
    float v[3] = {0, 0, 0};
    std::size_t start = 0;
    int n = 0;
    bool ok = true;
    while (ok && n < 4) {
      const std::size_t comma = t.find(',', start);
      const std::string part = t.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      const auto value = parse_double(part);
      if (!value || n >= 3) ok = false;
      else v[n++] = static_cast<float>(*value);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (!ok || n < 2) {
      throw InputError("", "camera",
                       fmt::format("'{}' is not a camera: expected front, side, back, top, follow, or "
                                   "AZ,EL[,DIST] (degrees, degrees, metres; 0,0 is the side view)",
                                   t));
    }
    if (n == 3 && v[2] <= 0.0f) throw InputError("", "camera", fmt::format("the distance in '{}' must be positive", t));
    s.kind = K::orbit;
    s.azimuth_degrees = v[0];
    s.elevation_degrees = v[1];
    s.distance = n == 3 ? v[2] : 0.0f;
  }
  return s;
}

std::string to_string(const CameraSpec& s) {
  switch (s.kind) {
    case CameraSpec::Kind::front: return "front";
    case CameraSpec::Kind::side: return "side";
    case CameraSpec::Kind::back: return "back";
    case CameraSpec::Kind::top: return "top";
    case CameraSpec::Kind::follow: return "follow";
    case CameraSpec::Kind::orbit: break;
  }
  return fmt::format("{:g},{:g},{:g}", s.azimuth_degrees, s.elevation_degrees, s.distance);
}

Camera frame_subject(const CameraSpec& spec, const Eigen::AlignedBox3f& subject, float aspect) {
  using K = CameraSpec::Kind;
  float az = 0.0f, el = 8.0f;  // a little above the pelvis looks natural for a standing body
  switch (spec.kind) {
    case K::side:
    case K::follow: az = 0.0f; break;
    case K::front: az = 90.0f; break;
    case K::back: az = -90.0f; break;
    case K::top:
      az = 0.0f;
      el = 89.0f;
      break;
    case K::orbit:
      az = spec.azimuth_degrees;
      el = spec.elevation_degrees;
      break;
  }
  Camera c;
  const Eigen::Vector3f centre = subject.isEmpty() ? Eigen::Vector3f(0, 1, 0) : subject.center();
  // Direction from target to eye: azimuth 0 on +Z (the right side), 90 on +X (the front).
  const float a = az * kDegrees, e = std::clamp(el, -89.0f, 89.0f) * kDegrees;
  const Eigen::Vector3f dir(std::cos(e) * std::sin(a), std::sin(e), std::cos(e) * std::cos(a));
  c.target = centre;
  if (spec.kind == K::top) c.up = Eigen::Vector3f::UnitX();
  float distance = spec.distance;
  if (distance <= 0.0f) {
    // Fit the box's bounding sphere in the narrower field of view, with 8% margin.
    const float radius = subject.isEmpty() ? 1.0f : 0.5f * subject.diagonal().norm();
    const float half_v = 0.5f * c.fov_y_degrees * kDegrees;
    const float half_h = std::atan(std::tan(half_v) * aspect);
    // The sphere over-frames a tall, thin body; its projection on the image plane is what counts,
    // so use the box's extent across the view instead where that is smaller.
    const Eigen::Vector3f ext = subject.isEmpty() ? Eigen::Vector3f(0.5f, 1.8f, 0.5f) : subject.sizes();
    const Eigen::Vector3f right = dir.cross(c.up).normalized();
    const Eigen::Vector3f up = right.cross(dir).normalized();
    const auto span = [&](const Eigen::Vector3f& axis) { return ext.cwiseProduct(axis).cwiseAbs().sum(); };
    const float half_width = 0.5f * span(right), half_height = 0.5f * span(up);
    const float depth = 0.5f * span(dir);
    distance = std::min(radius / std::sin(std::min(half_v, half_h)),
                        depth + std::max(half_height / std::tan(half_v), half_width / std::tan(half_h)));
    distance *= 1.08f;
  }
  c.eye = c.target + distance * dir;
  c.far_plane = distance * 4.0f + 20.0f;
  c.near_plane = std::max(0.02f, distance * 0.02f);
  return c;
}

FollowCamera::FollowCamera(const Camera& base, const Eigen::Vector3f& start)
    : base_(base), offset_(base.eye - base.target), position_(base.target) {
  position_.x() = start.x();
  position_.z() = start.z();
}

Camera FollowCamera::at(const Eigen::Vector3f& point, double t) {
  // Holt's double exponential smoothing of the horizontal position: a level and a trend, so a
  // subject moving at constant speed is followed with no lag (a plain low-pass lags by
  // speed * time constant, most of a metre when running), while the step-to-step sway of the
  // pelvis is smoothed out. Time constants: 0.25 s for the level, 0.5 s for the trend.
  if (!last_t_) {
    position_.x() = point.x();
    position_.z() = point.z();
    velocity_.setZero();
  } else {
    const double dt = std::max(0.0, t - *last_t_);
    const auto alpha = static_cast<float>(1.0 - std::exp(-dt / 0.25));
    const auto beta = static_cast<float>(1.0 - std::exp(-dt / 0.5));
    for (int axis : {0, 2}) {
      const float predicted = position_[axis] + velocity_[axis] * static_cast<float>(dt);
      const float level = alpha * point[axis] + (1.0f - alpha) * predicted;
      if (dt > 0.0)
        velocity_[axis] = beta * (level - position_[axis]) / static_cast<float>(dt) + (1.0f - beta) * velocity_[axis];
      position_[axis] = level;
    }
  }
  last_t_ = t;
  Camera c = base_;
  c.target = position_;
  c.eye = position_ + offset_;
  return c;
}

}  // namespace osimskin::render
