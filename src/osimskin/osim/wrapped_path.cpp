// The wrapped muscle path (see wrapped_path.hpp; algorithm after OpenSim 4.6 GeometryPath.cpp).
#include "osimskin/osim/wrapped_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/wrap_cylinder.hpp"
#include "osimskin/osim/wrap_ellipsoid.hpp"
#include "osimskin/osim/wrap_sphere.hpp"
#include "osimskin/osim/wrap_torus.hpp"

namespace osimskin::osim {

namespace {

constexpr double kConverged = 0.0005;  // m: OpenSim stops iterating wraps when the length moves less
constexpr int kMaxRounds = 8;

WrapResult wrap_segment(const WrapObject& obj, const PathWrap& pw, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                        bool single_wrap) {
  switch (obj.type) {
    case WrapType::cylinder: return wrap_cylinder(p1, p2, obj.radius, obj.length, obj.side, single_wrap);
    case WrapType::sphere: return wrap_sphere(p1, p2, obj.radius, obj.side);
    case WrapType::ellipsoid: return wrap_ellipsoid(p1, p2, obj.dimensions, obj.side, pw.method_kind);
    case WrapType::torus: return wrap_torus(p1, p2, obj.inner_radius, obj.outer_radius, obj.side, single_wrap);
  }
  return {};
}

bool same_wrap_object(const PathElement& a, const PathElement& b) {
  return a.wrap_object >= 0 && a.wrap_object == b.wrap_object;
}

// The point's ground location as OpenSim measures it (see AppliedWrap::measured).
const Eigen::Vector3d& measured(WrappedPath& path, const PathElement& e) {
  if (e.wrap < 0) return e.ground;
  AppliedWrap& w = path.wraps[static_cast<std::size_t>(e.wrap)];
  if (!w.is_measured[e.tangent]) {
    w.measured[e.tangent] = e.ground;
    w.is_measured[e.tangent] = true;
  }
  return w.measured[e.tangent];
}

// GeometryPath::calcLengthAfterPathComputation.
double path_length(WrappedPath& path) {
  double length = 0.0;
  for (std::size_t i = 1; i < path.elements.size(); ++i) {
    const PathElement& a = path.elements[i - 1];
    const PathElement& b = path.elements[i];
    length += same_wrap_object(a, b) ? b.wrap_length : (measured(path, b) - measured(path, a)).norm();
  }
  return length;
}

void remove_tangent_points(std::vector<PathElement>& elements, int wrap) {
  for (std::size_t j = 0; j < elements.size(); ++j) {
    if (elements[j].wrap == wrap) {
      elements.erase(elements.begin() + static_cast<std::ptrdiff_t>(j),
                     elements.begin() + static_cast<std::ptrdiff_t>(j + 2));
      return;
    }
  }
}

int element_of_point(const std::vector<PathElement>& elements, int point) {
  int found = -1;
  for (std::size_t j = 0; j < elements.size(); ++j) {
    if (elements[j].point == point) found = static_cast<int>(j);
  }
  return found;
}

// One PathWrap over the current path (GeometryPath::applyWrapObjects' inner step). Returns the
// code of the last segment tried (OpenSim's result[i]); false in `ok` when the range has no
// active point (OpenSim then stops applying wraps altogether).
WrapCode apply_wrap(const Model& model, const Muscle& muscle, int w, const double* q,
                    std::span<const RigidTransform> x_gb, WrappedPath& path, bool& ok) {
  ok = true;
  const PathWrap& pw = muscle.wraps[static_cast<std::size_t>(w)];
  AppliedWrap& applied = path.wraps[static_cast<std::size_t>(w)];
  remove_tangent_points(path.elements, w);
  applied.present = false;
  if (pw.wrap_index < 0) return WrapCode::no_wrap;  // the reader refuses these; a hand-built model may not
  const WrapObject& obj = model.wrap_objects[static_cast<std::size_t>(pw.wrap_index)];
  if (!obj.active) return WrapCode::no_wrap;

  const int last_point = static_cast<int>(muscle.points.size()) - 1;
  const int wrap_start = pw.range_begin < 1 ? 0 : std::min(pw.range_begin - 1, last_point);
  const int wrap_end = pw.range_end < 1 ? last_point : std::min(pw.range_end - 1, last_point);
  int first = wrap_start, last = wrap_end;
  while (first <= wrap_end && !path_point_active(muscle.points[static_cast<std::size_t>(first)], q)) ++first;
  while (last >= wrap_start && !path_point_active(muscle.points[static_cast<std::size_t>(last)], q)) --last;
  if (first > wrap_end || last < wrap_start) {
    ok = false;
    return WrapCode::no_wrap;
  }
  const int start = element_of_point(path.elements, first);
  const int end = element_of_point(path.elements, last);
  if (start < 0 || end < 0) {
    ok = false;
    return WrapCode::no_wrap;
  }

  const RigidTransform x_gw = x_gb[static_cast<std::size_t>(obj.body)] * obj.frame;
  const RigidTransform x_wg = x_gw.inverse();
  const bool single_wrap = muscle.wraps.size() == 1;
  WrapCode code = WrapCode::no_wrap;
  WrapResult best;
  int best_end = -1;
  double min_change = std::numeric_limits<double>::infinity();
  for (int pt1 = start; pt1 < end; ++pt1) {
    const PathElement e1 = path.elements[static_cast<std::size_t>(pt1)];
    const PathElement e2 = path.elements[static_cast<std::size_t>(pt1 + 1)];
    if (same_wrap_object(e1, e2)) continue;
    WrapResult wr = wrap_segment(obj, pw, x_wg.apply(e1.ground), x_wg.apply(e2.ground), single_wrap);
    code = wr.code;
    if (!wr.has_path) continue;  // no tangent points: it cannot be chosen (OpenSim's empty wrap_pts)
    if (wr.code == WrapCode::mandatory) {
      best = wr;
      best_end = pt1 + 1;
      break;
    }
    if (wr.code == WrapCode::wrapped) {
      // GeometryPath::calcPathLengthChange
      const Eigen::Vector3d& g1 = measured(path, e1);
      const Eigen::Vector3d& g2 = measured(path, e2);
      const double change =
          (x_gw.apply(wr.r1) - g1).norm() + wr.length + (g2 - x_gw.apply(wr.r2)).norm() - (g2 - g1).norm();
      if (change < min_change) {
        best = wr;
        best_end = pt1 + 1;
        min_change = change;
      }
    }
  }
  if (best_end < 0) return code;

  applied.present = true;
  applied.result = best;
  applied.x_ground_wrap = x_gw;
  PathElement t1, t2;
  t1.body = t2.body = obj.body;
  t1.local = obj.frame.apply(best.r1);
  t2.local = obj.frame.apply(best.r2);
  t1.ground = x_gw.apply(best.r1);
  t2.ground = x_gw.apply(best.r2);
  t1.wrap = t2.wrap = w;
  t1.wrap_object = t2.wrap_object = pw.wrap_index;
  t2.wrap_length = best.length;
  t2.tangent = 1;
  const auto at = path.elements.begin() + best_end;
  path.elements.insert(path.elements.insert(at, t1) + 1, t2);
  return code;
}

}  // namespace

void compute_wrapped_path(const Model& model, const Muscle& muscle, const double* q,
                          std::span<const RigidTransform> x_gb, WrappedPath& out) {
  out.elements.clear();
  for (std::size_t i = 0; i < muscle.points.size(); ++i) {
    const PathPoint& p = muscle.points[i];
    if (!path_point_active(p, q)) continue;
    PathElement e;
    e.body = p.body;
    e.point = static_cast<int>(i);
    e.local = path_point_in_body(p, q);
    e.ground = x_gb[static_cast<std::size_t>(p.body)].apply(e.local);
    out.elements.push_back(e);
  }
  const int n = static_cast<int>(muscle.wraps.size());
  out.wraps.assign(static_cast<std::size_t>(n), AppliedWrap{});
  out.rounds = 0;
  if (n > 0) {
    // Up to 8 wrap orders; the swap OpenSim makes after the first round needs only two slots.
    int order[2] = {0, 1};
    WrapCode first_codes[2] = {WrapCode::no_wrap, WrapCode::no_wrap};
    const int rounds = n < 2 ? 1 : kMaxRounds;
    double last_length = std::numeric_limits<double>::infinity();
    bool ok = true;
    for (int round = 0; round < rounds && ok; ++round) {
      out.rounds = round + 1;
      for (int i = 0; i < n && ok; ++i) {
        const int w = i < 2 ? order[i] : i;
        const WrapCode code = apply_wrap(model, muscle, w, q, x_gb, out, ok);
        if (i < 2) first_codes[i] = code;
      }
      if (!ok) break;
      const double length = path_length(out);
      if (std::abs(length - last_length) < kConverged) break;
      last_length = length;
      if (round == 0 && n > 1 && first_codes[0] == WrapCode::no_wrap && first_codes[1] == WrapCode::inside_radius) {
        order[0] = 1;
        order[1] = 0;
        remove_tangent_points(out.elements, 0);
        out.wraps[0].present = false;
      }
    }
  }
  out.length = path_length(out);
  for (PathElement& e : out.elements) e.measured = measured(out, e);
}

void wrapped_path_points(const WrappedPath& path, std::vector<Eigen::Vector3d>& out, std::vector<char>* is_path_point) {
  out.clear();
  if (is_path_point) is_path_point->clear();
  for (std::size_t i = 0; i < path.elements.size(); ++i) {
    const PathElement& e = path.elements[i];
    if (i > 0 && e.wrap >= 0 && path.elements[i - 1].wrap == e.wrap) {
      const AppliedWrap& w = path.wraps[static_cast<std::size_t>(e.wrap)];
      const int pieces = arc_draw_segments(w.result.arc);
      for (int k = 1; k < pieces; ++k) {
        out.push_back(w.x_ground_wrap.apply(arc_point(w.result.arc, static_cast<double>(k) / pieces)));
        if (is_path_point) is_path_point->push_back(0);
      }
    }
    out.push_back(e.ground);
    if (is_path_point) is_path_point->push_back(e.point >= 0 ? 1 : 0);
  }
}

double frozen_length(const Model& model, const Muscle& muscle, const WrappedPath& path, const double* q,
                     std::span<const RigidTransform> x_gb) {
  (void)model;
  double length = 0.0;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < path.elements.size(); ++i) {
    const PathElement& e = path.elements[i];
    const Eigen::Vector3d local =
        e.point >= 0 ? path_point_in_body(muscle.points[static_cast<std::size_t>(e.point)], q) : e.local;
    const Eigen::Vector3d g = x_gb[static_cast<std::size_t>(e.body)].apply(local);
    if (i > 0) {
      const PathElement& a = path.elements[i - 1];
      if (e.body != a.body) length += (g - previous).dot((e.measured - a.measured).normalized());
    }
    previous = g;
  }
  return length;
}

double moment_arm(const Model& model, const Muscle& muscle, const WrappedPath& path, const double* q, int coordinate,
                  MomentArmScratch& scratch, double h) {
  const auto dof = static_cast<Eigen::Index>(model.coordinates.size());
  scratch.q.resize(dof);
  scratch.x_gb.resize(model.bodies.size());
  double lengths[2];
  for (int side = 0; side < 2; ++side) {
    scratch.q = Eigen::Map<const Eigen::VectorXd>(q, dof);
    scratch.q[coordinate] += side == 0 ? h : -h;
    apply_couplers(model, scratch.q);
    body_transforms(model, scratch.q.data(), scratch.x_gb);
    lengths[side] = frozen_length(model, muscle, path, scratch.q.data(), scratch.x_gb);
  }
  return -(lengths[0] - lengths[1]) / (2.0 * h);
}

}  // namespace osimskin::osim
