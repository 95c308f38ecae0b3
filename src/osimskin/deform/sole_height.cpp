#include "osimskin/deform/sole_height.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/deform/body_roles.hpp"
#include "osimskin/geometry/procrustes.hpp"

namespace osimskin::deform {

SoleReference sole_reference(const fit::FittedBody& body, double band, int up_axis) {
  if (up_axis < 0 || up_axis > 2) throw std::invalid_argument(fmt::format("sole_reference: up axis {}", up_axis));
  SoleReference out;
  out.up_axis = up_axis;
  const std::vector<int> dominant = fit::dominant_body(body);
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < dominant.size(); ++v) {
    const int b = dominant[v];
    if (b < 0 || static_cast<std::size_t>(b) >= body.body_names.size() ||
        !is_foot_body(body.body_names[static_cast<std::size_t>(b)]))
      continue;
    out.foot_vertices.push_back(static_cast<int>(v));
    lowest = std::min(lowest, body.rest_vertices(static_cast<Eigen::Index>(v), up_axis));
  }
  if (out.foot_vertices.empty())
    throw std::invalid_argument("sole_reference: no vertex is dominated by a foot body (calcn, talus, toes, foot)");
  for (int v : out.foot_vertices)
    if (body.rest_vertices(v, up_axis) <= lowest + band) out.sole_vertices.push_back(v);
  return out;
}

SoleHeightError sole_height_error(const SoleReference& reference, Eigen::Ref<const MatrixX3dR> method,
                                  Eigen::Ref<const MatrixX3dR> lbs) {
  if (method.rows() != lbs.rows())
    throw std::invalid_argument(
        fmt::format("sole_height_error: {} method rows, {} LBS rows", method.rows(), lbs.rows()));
  const int up = reference.up_axis;
  double low_m = std::numeric_limits<double>::infinity(), low_l = low_m;
  for (int v : reference.foot_vertices) {
    if (v < 0 || v >= method.rows())
      throw std::invalid_argument(fmt::format("sole_height_error: vertex {} out of range", v));
    low_m = std::min(low_m, method(v, up));
    low_l = std::min(low_l, lbs(v, up));
  }
  SoleHeightError out;
  out.lowest_difference = reference.foot_vertices.empty() ? 0.0 : low_m - low_l;
  double sum = 0.0;
  for (int v : reference.sole_vertices) {
    const double d = method(v, up) - lbs(v, up);
    sum += d;
    out.max_abs_difference = std::max(out.max_abs_difference, std::abs(d));
  }
  if (!reference.sole_vertices.empty()) out.mean_difference = sum / static_cast<double>(reference.sole_vertices.size());
  return out;
}

}  // namespace osimskin::deform
