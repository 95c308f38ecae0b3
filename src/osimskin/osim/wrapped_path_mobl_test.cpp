// MoBL-ARMS (cylinders, ellipsoids, spheres, tori; no OpenSim oracle here): each arm coordinate
// swept over its range, the others at their defaults, every muscle's wrapped path checked for
// what must hold whatever OpenSim would print: finite lengths; a path from the origin point to
// the insertion; tangent points and drawn arcs on their surfaces; the lines into and out of a
// wrap not cutting into it; and, for paths with one wrap, a length that changes continuously
// with q while the wrap configuration (on which segment, which way round) stays the same. Changes of
// configuration can and do make the length jump (OpenSim's quadrant rules and its tori, whose
// 10 km cylinder wraps far segments); they are counted and printed, not judged.
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/wrapped_path.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

using Eigen::Vector3d;

// How far p (in the object's frame) lies inside the object, in metres (negative: outside).
double depth_inside(const WrapObject& o, const Vector3d& p) {
  switch (o.type) {
    case WrapType::cylinder: return std::abs(p.z()) > 0.5 * o.length ? -1.0 : o.radius - p.head<2>().norm();
    case WrapType::sphere: return o.radius - p.norm();
    case WrapType::ellipsoid: return (1.0 - p.cwiseQuotient(o.dimensions).norm()) * o.dimensions.minCoeff();
    case WrapType::torus: return o.inner_radius - std::hypot(std::hypot(p.x(), p.y()) - o.outer_radius, p.z());
  }
  return -1.0;
}

// How far p (in the object's frame) lies off the surface the kernel wraps over, in metres: the
// cylinder's side (any height: a tangent point may lie past one end), the sphere, the
// ellipsoid, and for a torus the tube's tangent cylinder that OpenSim wraps over instead.
double off_surface(const WrapObject& o, const WrapArc& arc, const Vector3d& p) {
  switch (o.type) {
    case WrapType::cylinder: return o.radius - p.head<2>().norm();
    case WrapType::torus: return o.inner_radius - arc.to_wrap.inverse().apply(p).head<2>().norm();
    default: break;
  }
  return depth_inside(o, p);
}

// How many rounds of wrapping ran, which elements the path holds, which way each arc turns, and
// which wraps were measured in an earlier round (OpenSim keeps those points' first ground
// locations; see AppliedWrap): with several wraps, each changes the length discontinuously.
std::string configuration(const WrappedPath& path) {
  std::string s = std::to_string(path.rounds) + ":";  // OpenSim's 0.5 mm convergence ends the rounds
  for (const auto& e : path.elements) s += e.wrap >= 0 ? "w" + std::to_string(e.wrap) : "p" + std::to_string(e.point);
  for (const auto& w : path.wraps) {
    const double turn = w.result.arc.kind == ArcKind::ellipsoid ? w.result.arc.dphi : w.result.arc.angle;
    s += w.present ? (turn < 0 ? "-" : "+") : ".";
    s += w.is_measured[0] ? "m" : "";  // applied in an earlier round: its stale points count
  }
  return s;
}

// The length and configuration of one muscle with coordinate c at value v (others default).
std::pair<double, std::string> at(const Model& model, const Muscle& muscle, int c, double v) {
  Eigen::VectorXd q = default_coordinates(model);
  q[c] = v;
  apply_couplers(model, q);
  const auto x = body_transforms(model, q);
  WrappedPath path;
  compute_wrapped_path(model, muscle, q.data(), x, path);
  return {path.length, configuration(path)};
}

// The length step left across [a, b] after 30 halvings that keep the configuration `config`
// (0 when the configuration changes inside: then the step is a configuration change).
double jump_within_configuration(const Model& model, const Muscle& muscle, int c, double a, double b,
                                 const std::string& config) {
  double la = at(model, muscle, c, a).first, lb = at(model, muscle, c, b).first;
  for (int i = 0; i < 30; ++i) {
    const double mid = 0.5 * (a + b);
    const auto [lm, cm] = at(model, muscle, c, mid);
    if (cm != config) return 0.0;
    if (std::abs(lm - la) > std::abs(lb - lm)) {
      b = mid, lb = lm;
    } else {
      a = mid, la = lm;
    }
  }
  return std::abs(lb - la);
}

TEST(WrappedPathMobl, EveryMusclePathIsSoundOverEveryArmCoordinatesRange) {
  const Model model = read_model(test::data("field-models/CEINMS-RT-UpperLimbModel/MOBL_ARMS_41.osim"));
  ASSERT_EQ(model.muscles.size(), 54u);
  const char* sweeps[] = {"elv_angle", "shoulder_elv", "shoulder_rot", "elbow_flexion",
                          "pro_sup",   "deviation",    "flexion"};
  constexpr int kSteps = 240;
  WrappedPath path;
  std::vector<Vector3d> drawn;
  std::size_t paths = 0, wraps_seen = 0, configuration_jumps = 0;
  double worst_surface = 0.0, worst_cut = 0.0, worst_smooth_step = 0.0;
  std::string worst_smooth_where, worst_cut_where;
  for (const char* name : sweeps) {
    const int c = model.coordinate_index(name);
    ASSERT_GE(c, 0) << name;
    const double lo = model.coordinates[c].range_min, hi = model.coordinates[c].range_max, h = (hi - lo) / kSteps;
    std::vector<double> previous_length(model.muscles.size());
    std::vector<std::string> previous_config(model.muscles.size());
    for (int k = 0; k <= kSteps; ++k) {
      Eigen::VectorXd q = default_coordinates(model);
      q[c] = lo + k * h;
      apply_couplers(model, q);
      const auto x = body_transforms(model, q);
      for (std::size_t m = 0; m < model.muscles.size(); ++m) {
        const Muscle& muscle = model.muscles[m];
        compute_wrapped_path(model, muscle, q.data(), x, path);
        ++paths;
        ASSERT_TRUE(std::isfinite(path.length)) << muscle.name << " at " << name << " = " << q[c];
        ASSERT_GT(path.length, 0.0) << muscle.name;
        EXPECT_EQ(path.elements.front().point, 0) << muscle.name;
        EXPECT_EQ(path.elements.back().point, static_cast<int>(muscle.points.size()) - 1) << muscle.name;
        for (std::size_t i = 0; i < path.elements.size(); ++i) {
          const PathElement& e = path.elements[i];
          if (e.wrap < 0 || e.tangent != 0) continue;
          ++wraps_seen;
          const AppliedWrap& w = path.wraps[static_cast<std::size_t>(e.wrap)];
          const WrapObject& obj = model.wrap_objects[static_cast<std::size_t>(muscle.wraps[e.wrap].wrap_index)];
          const RigidTransform to_wrap = w.x_ground_wrap.inverse();
          // On the surface: the tangent points and the drawn arc (the ellipsoid's tangent points
          // to OpenSim's solver tolerance, a few micrometres).
          for (int k2 = 0; k2 <= 8; ++k2) {
            const Vector3d p = k2 == 0 ? w.result.r1 : k2 == 8 ? w.result.r2 : arc_point(w.result.arc, k2 / 8.0);
            worst_surface = std::max(worst_surface, std::abs(off_surface(obj, w.result.arc, p)));
          }
          // The straight lines into r1 and out of r2 do not cut into the object, where both
          // neighbours are path points (a neighbouring wrap's tangent points may have moved
          // since this wrap was computed: OpenSim applies wraps in turn).
          if (path.elements[i - 1].wrap >= 0 || path.elements[i + 2].wrap >= 0) continue;
          const Vector3d in = to_wrap.apply(path.elements[i - 1].ground),
                         out = to_wrap.apply(path.elements[i + 2].ground);
          for (int s = 1; s < 20; ++s) {
            const auto inside = [&](const Vector3d& p) {
              return obj.type == WrapType::torus ? off_surface(obj, w.result.arc, p) : depth_inside(obj, p);
            };
            const double d = std::max(inside(in + (w.result.r1 - in) * (s / 20.0)),
                                      inside(w.result.r2 + (out - w.result.r2) * (s / 20.0)));
            if (d > worst_cut) {
              worst_cut = d;
              worst_cut_where = muscle.name + " over " + obj.name + " at " + name + " = " + std::to_string(q[c]);
            }
          }
        }
        wrapped_path_points(path, drawn);
        for (std::size_t i = 1; i < drawn.size(); ++i) EXPECT_TRUE(drawn[i].allFinite()) << muscle.name;
        const std::string config = configuration(path);
        if (k > 0) {
          const double step = std::abs(path.length - previous_length[m]);
          if (config != previous_config[m]) {
            configuration_jumps += step > 0.005 ? 1 : 0;
          } else if (step > 0.002 && muscle.wraps.size() == 1) {
            // Steep or broken? Halve the interval, keeping the half where the length moves most,
            // while the configuration holds: a continuous length's step shrinks with it.
            const double jump = jump_within_configuration(model, muscle, c, q[c] - h, q[c], config);
            if (jump > worst_smooth_step) {
              worst_smooth_step = jump;
              worst_smooth_where = muscle.name + " at " + name + " = " + std::to_string(q[c]);
            }
          }
        }
        previous_length[m] = path.length;
        previous_config[m] = config;
      }
    }
  }
  std::printf(
      "MoBL-ARMS: %zu paths, %zu wraps; off-surface %.2g m; deepest cut %.2g m (%s); largest jump "
      "within a configuration %.2g m (%s); %zu configuration changes with a step over 5 mm\n",
      paths, wraps_seen, worst_surface, worst_cut, worst_cut_where.c_str(), worst_smooth_step,
      worst_smooth_where.c_str(), configuration_jumps);
  EXPECT_GT(wraps_seen, paths / 4);
  EXPECT_LT(worst_surface, 5e-6);
  EXPECT_LT(worst_cut, 5e-6);  // the ellipsoid's tangency is that of its solver, as above
  // Within a configuration a single wrap's length is continuous: after 30 halvings of a steep
  // step (to ~1e-11 rad) what is left is below a micrometre. (With several wraps OpenSim's
  // iteration adds discontinuities of its own: when a round's tangent points are first measured,
  // which segment comparisons touch them, how many rounds run; not checked.)
  EXPECT_LT(worst_smooth_step, 1e-6) << worst_smooth_where;
}

}  // namespace
}  // namespace osimskin::osim
