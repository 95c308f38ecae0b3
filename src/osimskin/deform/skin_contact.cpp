#include "osimskin/deform/skin_contact.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iterator>
#include <stdexcept>

#include "osimskin/core/parse.hpp"
#include "osimskin/deform/body_regions.hpp"
#include "osimskin/deform/body_roles.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/procrustes.hpp"
#include "osimskin/geometry/vertex_normals.hpp"

namespace osimskin::deform {

namespace {

bool within_one_group(const std::vector<int>& digits, const std::pair<int, int>& pair) {
  const int a = digits[static_cast<std::size_t>(pair.first)];
  return a >= 0 && a == digits[static_cast<std::size_t>(pair.second)];
}

// Whether p, in the triangle's plane, lies on the triangle or near it (barycentric coordinates
// no less than -1, a triangle's size off it): beyond that the plane says nothing of how deep p
// went in.
bool projects_near(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const Eigen::Vector3d& c) {
  const Eigen::Vector3d e0 = b - a, e1 = c - a, d = p - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1), d20 = d.dot(e0), d21 = d.dot(e1);
  const double den = d00 * d11 - d01 * d01;
  if (den <= 0.0) return false;
  const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
  constexpr double kSlack = -1.0;
  return v >= kSlack && w >= kSlack && 1.0 - v - w >= kSlack;
}

}  // namespace

std::vector<bool> firm_vertices(const osim::Model& model, const fit::FittedBody& body) {
  const std::vector<int> dominant = fit::dominant_body(body);
  std::vector<bool> firm(dominant.size(), false);
  for (std::size_t v = 0; v < dominant.size(); ++v) {
    const int b = dominant[v];
    if (b < 0) continue;
    const std::string& name = model.bodies[static_cast<std::size_t>(b)].name;
    firm[v] = is_hand_body(name) || is_foot_body(name);
  }
  return firm;
}

std::vector<int> triangle_digit_groups(const osim::Model& model, const fit::FittedBody& body) {
  // Hands (and fingers) are one group: the fingers of both hands may meet; each toes body its own.
  std::vector<int> group(model.bodies.size(), -1);
  for (std::size_t b = 1; b < model.bodies.size(); ++b) {
    const std::string name = ascii_lower(model.bodies[b].name);
    if (name.find("hand") != std::string::npos || name.find("finger") != std::string::npos) {
      group[b] = 0;
    } else if (name.find("toe") != std::string::npos) {
      group[b] = 1 + static_cast<int>(b);
    }
  }
  const std::vector<int> dominant = triangle_dominant_body(body);
  std::vector<int> out(dominant.size(), -1);
  for (std::size_t f = 0; f < dominant.size(); ++f) {
    if (dominant[f] >= 0) out[f] = group[static_cast<std::size_t>(dominant[f])];
  }
  return out;
}

YieldingParts hand_parts(const osim::Model& model, const fit::FittedBody& body) {
  YieldingParts out;
  const std::size_t nb = model.bodies.size();
  std::vector<int> part_of_body(nb, -1), joint_of_body(nb, -1), children(nb, 0);
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    const osim::Joint& joint = model.joints[j];
    joint_of_body[static_cast<std::size_t>(joint.child_body)] = static_cast<int>(j);
    if (joint.parent_body >= 0) ++children[static_cast<std::size_t>(joint.parent_body)];
  }
  const auto centre = [&](int b) {  // the rest position of the joint that b hangs from
    const osim::Joint& joint = model.joints[static_cast<std::size_t>(joint_of_body[static_cast<std::size_t>(b)])];
    return body.bind[static_cast<std::size_t>(b)].apply(joint.child_offset.translation);
  };
  struct Arm {
    Eigen::Vector3d shoulder, wrist;
  };
  std::vector<Arm> arms;
  for (const osim::Joint& joint : model.joints) {  // parents before children
    const auto child = static_cast<std::size_t>(joint.child_body);
    if (joint.parent_body >= 0 && part_of_body[static_cast<std::size_t>(joint.parent_body)] >= 0) {
      part_of_body[child] = part_of_body[static_cast<std::size_t>(joint.parent_body)];
      continue;
    }
    if (!is_hand_body(model.bodies[child].name)) continue;
    const int part = out.count++;
    part_of_body[child] = part;
    // The arm: up from the hand while each body carries only the next (to the shoulder), short
    // of the model's root body (an arm-only model's base).
    const auto arm_body = [&](int up) {
      if (up <= 0 || children[static_cast<std::size_t>(up)] != 1 || part_of_body[static_cast<std::size_t>(up)] >= 0)
        return false;
      const int j = joint_of_body[static_cast<std::size_t>(up)];
      return j >= 0 && model.joints[static_cast<std::size_t>(j)].parent_body > 0;
    };
    int top = static_cast<int>(child);
    for (int up = joint.parent_body; arm_body(up);
         up = model.joints[static_cast<std::size_t>(joint_of_body[static_cast<std::size_t>(up)])].parent_body) {
      part_of_body[static_cast<std::size_t>(up)] = part;
      top = up;
    }
    arms.push_back({centre(top), centre(static_cast<int>(child))});
  }
  const auto nv = static_cast<std::size_t>(body.weight_bodies.rows());
  out.part.assign(nv, -1);
  out.weight.assign(nv, 0.0);
  for (std::size_t v = 0; v < nv; ++v) {
    double on_arm = 0.0;
    for (int k = 0; k < 4; ++k) {
      const int b = body.weight_bodies(static_cast<Eigen::Index>(v), k);
      if (b < 0 || part_of_body[static_cast<std::size_t>(b)] < 0) continue;
      out.part[v] = part_of_body[static_cast<std::size_t>(b)];
      on_arm += body.weight_values(static_cast<Eigen::Index>(v), k);
    }
    if (out.part[v] < 0) continue;
    // Along the arm at rest (straight there): 0 at the shoulder, 1 from the wrist on.
    const Arm& arm = arms[static_cast<std::size_t>(out.part[v])];
    const Eigen::Vector3d axis = arm.wrist - arm.shoulder;
    const double length2 = axis.squaredNorm();
    const double along =
        length2 > 0.0
            ? std::clamp(
                  (body.rest_vertices.row(static_cast<Eigen::Index>(v)).transpose() - arm.shoulder).dot(axis) / length2,
                  0.0, 1.0)
            : 1.0;
    out.weight[v] = on_arm * along;
  }
  return out;
}

SkinContact::SkinContact(const fit::FittedBody& body, std::vector<bool> firm, std::vector<int> digits,
                         SkinContactOptions options, YieldingParts yielding)
    : triangles_(body.triangles),
      firm_(std::move(firm)),
      digits_(std::move(digits)),
      options_(options),
      yielding_(std::move(yielding)) {
  const auto nv = static_cast<std::size_t>(body.rest_vertices.rows());
  const auto nf = static_cast<std::size_t>(triangles_.rows());
  if (firm_.size() != nv || digits_.size() != nf) {
    throw std::invalid_argument("SkinContact: firm needs one entry per vertex and digits one per triangle");
  }
  if (yielding_.count == 0) {
    yielding_.part.assign(nv, -1);
    yielding_.weight.assign(nv, 0.0);
  }
  if (yielding_.part.size() != nv || yielding_.weight.size() != nv) {
    throw std::invalid_argument("SkinContact: the yielding parts need one entry per vertex");
  }
  // Each part's vertices that its shift moves (the shoulder's, weight 0, stay), as compressed rows.
  const auto moves = [&](std::size_t v) { return yielding_.part[v] >= 0 && yielding_.weight[v] > 0.0; };
  part_start_.assign(static_cast<std::size_t>(yielding_.count) + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    if (moves(v)) ++part_start_[static_cast<std::size_t>(yielding_.part[v]) + 1];
  }
  for (int p = 0; p < yielding_.count; ++p)
    part_start_[static_cast<std::size_t>(p) + 1] += part_start_[static_cast<std::size_t>(p)];
  part_vertices_.resize(static_cast<std::size_t>(part_start_.back()));
  {
    std::vector<int> fill(part_start_.begin(), part_start_.end() - 1);
    for (std::size_t v = 0; v < nv; ++v) {
      if (moves(v))
        part_vertices_[static_cast<std::size_t>(fill[static_cast<std::size_t>(yielding_.part[v])]++)] =
            static_cast<int>(v);
    }
  }
  shift_sum_.assign(static_cast<std::size_t>(yielding_.count), Eigen::Vector3d::Zero());
  shift_need_.assign(static_cast<std::size_t>(yielding_.count), 0.0);
  shift_total_.assign(static_cast<std::size_t>(yielding_.count), 0.0);
  shift_.assign(static_cast<std::size_t>(yielding_.count), Eigen::Vector3d::Zero());
  // Vertex rings and the triangles about each vertex, as compressed rows.
  std::vector<std::vector<int>> next(nv);
  vertex_start_.assign(nv + 1, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = triangles_(static_cast<Eigen::Index>(f), k),
                b = triangles_(static_cast<Eigen::Index>(f), (k + 1) % 3);
      next[static_cast<std::size_t>(a)].push_back(b);
      next[static_cast<std::size_t>(b)].push_back(a);
      ++vertex_start_[static_cast<std::size_t>(a) + 1];
    }
  }
  ring_start_.assign(nv + 1, 0);
  for (std::size_t v = 0; v < nv; ++v) {
    auto& n = next[v];
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    ring_start_[v + 1] = ring_start_[v] + static_cast<int>(n.size());
    vertex_start_[v + 1] += vertex_start_[v];
  }
  ring_.reserve(static_cast<std::size_t>(ring_start_[nv]));
  for (const auto& n : next) ring_.insert(ring_.end(), n.begin(), n.end());
  vertex_triangles_.resize(static_cast<std::size_t>(vertex_start_[nv]));
  std::vector<int> fill(vertex_start_.begin(), vertex_start_.end() - 1);
  for (std::size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      vertex_triangles_[static_cast<std::size_t>(
          fill[static_cast<std::size_t>(triangles_(static_cast<Eigen::Index>(f), k))]++)] = static_cast<int>(f);
    }
  }
  push_.assign(nv, 0.0);
  total_.assign(nv, 0.0);
  relaxed_total_.assign(nv, 0.0);
  moved_vertex_.assign(nv, 0);
  step_vertex_.assign(nv, 0);
  pushed_.assign(nv, 0);
  relaxed_.assign(nv, 0);
  moved_triangle_.assign(nf, 0);
  step_triangle_.assign(nf, 0);
  normals_.resize(static_cast<Eigen::Index>(nv), 3);
  // The hierarchy is built once, on the rest skin, and refitted to each frame: the skin's
  // parts move as wholes, so the rest pose's grouping stays a good one.
  tree_.build(body.rest_vertices, triangles_);
  first_groups_ = digits_;
  if (options_.rigid_parts) {
    // A vertex is carried rigidly when one body holds all of its weight (stored as floats).
    const int offset = 1 + (digits_.empty() ? 0 : std::max(0, *std::max_element(digits_.begin(), digits_.end())));
    const auto rigid_body = [&](int v) {
      for (int k = 0; k < 4; ++k) {
        if (body.weight_bodies(v, k) >= 0 && body.weight_values(v, k) >= 1.0f - 1e-6f) return body.weight_bodies(v, k);
      }
      return -1;
    };
    for (std::size_t f = 0; f < nf; ++f) {
      if (first_groups_[f] >= 0) continue;
      const int b = rigid_body(triangles_(static_cast<Eigen::Index>(f), 0));
      if (b >= 0 && b == rigid_body(triangles_(static_cast<Eigen::Index>(f), 1)) &&
          b == rigid_body(triangles_(static_cast<Eigen::Index>(f), 2))) {
        first_groups_[f] = offset + b;
      }
    }
  }
}

std::size_t SkinContact::find_pairs(Eigen::Ref<const MatrixX3dR> skin, bool first) {
  const auto outside_digits = [&](const std::pair<int, int>& pr) { return !within_one_group(digits_, pr); };
  if (first) {
    tree_.refit(skin);
    tree_.all_pairs(skin, &found_, groups_);
    pairs_.clear();
    std::copy_if(found_.begin(), found_.end(), std::back_inserter(pairs_), outside_digits);
    return pairs_.size();
  }
  // Two triangles that did not move in the last step cross as they did; the moved ones are
  // tested anew.
  tree_.refit(skin, step_triangles_);
  kept_.clear();
  for (const auto& pr : pairs_) {
    if (!step_triangle_[static_cast<std::size_t>(pr.first)] && !step_triangle_[static_cast<std::size_t>(pr.second)])
      kept_.push_back(pr);
  }
  tree_.pairs_with(skin, step_triangles_, found_, digits_);
  std::copy_if(found_.begin(), found_.end(), std::back_inserter(kept_), outside_digits);
  std::sort(kept_.begin(), kept_.end());
  std::swap(pairs_, kept_);
  return pairs_.size();
}

void SkinContact::vertex_normal(Eigen::Ref<const MatrixX3dR> skin, int v) {
  Eigen::RowVector3d n = Eigen::RowVector3d::Zero();
  for (int e = vertex_start_[static_cast<std::size_t>(v)]; e < vertex_start_[static_cast<std::size_t>(v) + 1]; ++e) {
    const int f = vertex_triangles_[static_cast<std::size_t>(e)];
    n += (skin.row(triangles_(f, 1)) - skin.row(triangles_(f, 0)))
             .cross(skin.row(triangles_(f, 2)) - skin.row(triangles_(f, 0)));
  }
  const double len = n.norm();
  normals_.row(v) = len > 0.0 ? Eigen::RowVector3d(n / len) : Eigen::RowVector3d::Zero();
}

void SkinContact::mark_moved(int v) {
  if (step_vertex_[static_cast<std::size_t>(v)]) return;
  step_vertex_[static_cast<std::size_t>(v)] = 1;
  step_vertices_.push_back(v);
}

void SkinContact::push(Eigen::Ref<MatrixX3dR> skin) {
  constexpr double kMinFacing = 0.5;  // cos 60 deg: a push along a normal far from the plane's would run along it
  const auto request = [&](int v, double d) {
    double& p = push_[static_cast<std::size_t>(v)];
    if (p == 0.0) pushed_list_.push_back(v);
    p = std::max(p, d);
  };
  for (const auto& pr : pairs_) {
    for (int side = 0; side < 2; ++side) {
      const int f = side ? pr.second : pr.first, g = side ? pr.first : pr.second;
      bool f_firm = true, g_firm = true;
      for (int k = 0; k < 3; ++k) {
        f_firm = f_firm && firm_[static_cast<std::size_t>(triangles_(f, k))];
        g_firm = g_firm && firm_[static_cast<std::size_t>(triangles_(g, k))];
      }
      // Relaxed: soft corners, and firm ones where two firm parts cross (a toe crease).
      for (int k = 0; k < 3; ++k) {
        const int v = triangles_(f, k);
        if ((!firm_[static_cast<std::size_t>(v)] || (f_firm && g_firm)) && !relaxed_[static_cast<std::size_t>(v)]) {
          relaxed_[static_cast<std::size_t>(v)] = 1;
          relaxed_list_.push_back(v);
        }
      }
      const Eigen::Vector3d g0 = skin.row(triangles_(g, 0)).transpose(), g1 = skin.row(triangles_(g, 1)).transpose(),
                            g2 = skin.row(triangles_(g, 2)).transpose();
      const Eigen::Vector3d ng_raw = (g1 - g0).cross(g2 - g0);
      const double ng_len = ng_raw.norm();
      if (ng_len == 0.0) continue;
      const Eigen::Vector3d ng = ng_raw / ng_len;
      const double share = f_firm == g_firm ? 0.5 : (f_firm ? 0.0 : 1.0);
      if (share == 0.0) {
        // f is firm, g soft: f's corners that entered g push g's corners in (a hand's small
        // triangles in a thigh's large ones, whose corners project far off the hand's).
        // What g's corners cannot give within max_push, a yielding part (a hand) takes.
        double room = options_.max_push;
        for (int j = 0; j < 3; ++j)
          room = std::min(room, options_.max_push - total_[static_cast<std::size_t>(triangles_(g, j))]);
        for (int k = 0; k < 3; ++k) {
          const int v = triangles_(f, k);
          const Eigen::Vector3d p = skin.row(v).transpose();
          const double s = ng.dot(p - g0);
          if (s >= 0.0 || s < -options_.max_depth || !projects_near(p - s * ng, g0, g1, g2)) continue;
          const double need = options_.margin - s;
          for (int j = 0; j < 3; ++j) {
            const int u = triangles_(g, j);
            const double along = normals_.row(u).dot(ng.transpose());
            if (along <= 0.0) continue;
            request(u, std::min(options_.max_pass_push, need / std::max(along, kMinFacing)));
          }
          const int part = yielding_.part[static_cast<std::size_t>(v)];
          if (part >= 0 && need > room) {
            shift_sum_[static_cast<std::size_t>(part)] += (need - room) * ng;
            shift_need_[static_cast<std::size_t>(part)] =
                std::max(shift_need_[static_cast<std::size_t>(part)], need - room);
          }
        }
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        const int v = triangles_(f, k);
        const Eigen::Vector3d p = skin.row(v).transpose();
        const double s = ng.dot(p - g0);
        if (s >= 0.0 || s < -options_.max_depth || !projects_near(p - s * ng, g0, g1, g2)) continue;
        const double facing = -normals_.row(v).dot(ng.transpose());
        if (facing <= 0.0) continue;  // a fold: left to the relaxation
        request(v, std::min(options_.max_pass_push, share * (options_.margin - s) / std::max(facing, kMinFacing)));
      }
    }
  }
  // Spread: each ring out takes half of the largest push beside it (a max-dilation along the
  // mesh, ring by ring from the pushed corners).
  for (int v : pushed_list_) pushed_[static_cast<std::size_t>(v)] = 1;
  frontier_.assign(pushed_list_.begin(), pushed_list_.end());
  for (int ring = 0; ring < options_.spread_rings; ++ring) {
    next_.clear();
    for (int v : frontier_) {
      const double half = 0.5 * push_[static_cast<std::size_t>(v)];
      for (int e = ring_start_[static_cast<std::size_t>(v)]; e < ring_start_[static_cast<std::size_t>(v) + 1]; ++e) {
        const int u = ring_[static_cast<std::size_t>(e)];
        double& pu = push_[static_cast<std::size_t>(u)];
        if (pu >= half) continue;
        if (pu == 0.0) pushed_list_.push_back(u);
        pu = half;
        next_.push_back(u);
      }
    }
    std::sort(next_.begin(), next_.end());
    next_.erase(std::unique(next_.begin(), next_.end()), next_.end());
    std::swap(frontier_, next_);
  }
  for (int v : pushed_list_) {
    const auto i = static_cast<std::size_t>(v);
    const double d = std::min(push_[i], options_.max_push - total_[i]);
    push_[i] = 0.0;
    if (d <= 0.0) continue;
    total_[i] += d;
    mark_moved(v);
    skin.row(v) -= d * normals_.row(v);
  }
  pushed_list_.clear();
  shift_parts(skin);
}

void SkinContact::shift_parts(Eigen::Ref<MatrixX3dR> skin) {
  for (std::size_t part = 0; part < shift_sum_.size(); ++part) {
    const double need = shift_need_[part], sum = shift_sum_[part].norm();
    const Eigen::Vector3d direction = sum > 0.0 ? Eigen::Vector3d(shift_sum_[part] / sum) : Eigen::Vector3d::Zero();
    shift_sum_[part].setZero();
    shift_need_[part] = 0.0;
    const double length = std::min({need, options_.max_pass_hand_shift, options_.max_hand_shift - shift_total_[part]});
    if (sum == 0.0 || length <= 0.0) continue;
    shift_total_[part] += length;
    shift_[part] += length * direction;
    const Eigen::RowVector3d step = (length * direction).transpose();
    for (int e = part_start_[part]; e < part_start_[part + 1]; ++e) {
      const int v = part_vertices_[static_cast<std::size_t>(e)];
      skin.row(v) += yielding_.weight[static_cast<std::size_t>(v)] * step;
      mark_moved(v);
    }
  }
}

void SkinContact::relax(Eigen::Ref<MatrixX3dR> skin) {
  // The crossing corners and their ring, on soft parts; a corner pushed in this pass keeps its
  // push (relaxed, a dent against a firm part would be pulled back out by its ring as far as it
  // went in).
  const std::size_t corners = relaxed_list_.size();
  for (std::size_t i = 0; i < corners; ++i) {
    const int v = relaxed_list_[i];
    for (int e = ring_start_[static_cast<std::size_t>(v)]; e < ring_start_[static_cast<std::size_t>(v) + 1]; ++e) {
      const int u = ring_[static_cast<std::size_t>(e)];
      if (!relaxed_[static_cast<std::size_t>(u)] && !firm_[static_cast<std::size_t>(u)]) {
        relaxed_[static_cast<std::size_t>(u)] = 2;
        relaxed_list_.push_back(u);
      }
    }
  }
  std::erase_if(relaxed_list_, [&](int v) {
    const bool keep = !pushed_[static_cast<std::size_t>(v)] &&
                      ring_start_[static_cast<std::size_t>(v) + 1] > ring_start_[static_cast<std::size_t>(v)];
    if (!keep) relaxed_[static_cast<std::size_t>(v)] = 0;
    return !keep;
  });
  relaxed_to_.resize(static_cast<Eigen::Index>(relaxed_list_.size()), 3);
  for (int step = 0; step < options_.relax_steps; ++step) {
    // Jacobi: every new position from the old ones, then all written.
    for (std::size_t i = 0; i < relaxed_list_.size(); ++i) {
      const int v = relaxed_list_[i];
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      for (int e = ring_start_[static_cast<std::size_t>(v)]; e < ring_start_[static_cast<std::size_t>(v) + 1]; ++e)
        mean += skin.row(ring_[static_cast<std::size_t>(e)]);
      mean /=
          static_cast<double>(ring_start_[static_cast<std::size_t>(v) + 1] - ring_start_[static_cast<std::size_t>(v)]);
      // Bounded as the pushes are, apart from them: a step no longer than two passes' push, the
      // relaxation's moves within max_push (on a coarse patch the ring's mean is far off).
      Eigen::RowVector3d step_move = options_.relax_rate * (mean - skin.row(v));
      const double norm = step_move.norm();
      const double length = std::min(
          {norm, 2.0 * options_.max_pass_push, options_.max_push - relaxed_total_[static_cast<std::size_t>(v)]});
      if (length <= 0.0 || norm == 0.0) {
        relaxed_to_.row(static_cast<Eigen::Index>(i)) = skin.row(v);
        continue;
      }
      relaxed_total_[static_cast<std::size_t>(v)] += length;
      relaxed_to_.row(static_cast<Eigen::Index>(i)) = skin.row(v) + step_move * (length / norm);
    }
    for (std::size_t i = 0; i < relaxed_list_.size(); ++i)
      skin.row(relaxed_list_[i]) = relaxed_to_.row(static_cast<Eigen::Index>(i));
  }
  for (int v : relaxed_list_) {
    mark_moved(v);
    relaxed_[static_cast<std::size_t>(v)] = 0;
  }
  relaxed_list_.clear();
}

void SkinContact::apply(Eigen::Ref<MatrixX3dR> skin, bool again) {
  const std::size_t nv = push_.size();
  if (static_cast<std::size_t>(skin.rows()) != nv)
    throw std::invalid_argument("SkinContact::apply: the skin has another vertex count");
  if (!again || groups_.size() != first_groups_.size()) groups_ = first_groups_;
  if (again) {
    for (int f : moved_triangles_) groups_[static_cast<std::size_t>(f)] = digits_[static_cast<std::size_t>(f)];
  }
  stats_ = {};
  // Again in the same frame: a hand's shift goes on from the last apply's (max_hand_shift bounds
  // the frame's).
  if (!again) {
    std::fill(shift_total_.begin(), shift_total_.end(), 0.0);
    std::fill(shift_.begin(), shift_.end(), Eigen::Vector3d::Zero());
  }
  for (int f : moved_triangles_) moved_triangle_[static_cast<std::size_t>(f)] = 0;
  moved_triangles_.clear();
  moved_vertices_ = 0;
  bool normals_fresh = false;
  for (int pass = 0;; ++pass) {
    const std::size_t crossing = find_pairs(skin, pass == 0);
    for (int f : step_triangles_) step_triangle_[static_cast<std::size_t>(f)] = 0;
    step_triangles_.clear();
    if (pass == 0) stats_.pairs_before = crossing;
    stats_.pairs_after = crossing;
    if (crossing == 0 || pass == options_.max_passes) break;
    if (!normals_fresh) {
      // All normals once a frame (and the per-frame tallies), then only where the skin moved.
      geometry::unit_area_weighted_normals(skin, triangles_, normals_);
      std::fill(total_.begin(), total_.end(), 0.0);
      std::fill(relaxed_total_.begin(), relaxed_total_.end(), 0.0);
      start_ = skin;
      std::fill(moved_vertex_.begin(), moved_vertex_.end(), 0);
      normals_fresh = true;
    }
    stats_.passes = pass + 1;
    push(skin);
    relax(skin);
    std::fill(pushed_.begin(), pushed_.end(), 0);
    // The step's moved triangles (for the next pass's test) and the normals about them.
    for (int v : step_vertices_) {
      step_vertex_[static_cast<std::size_t>(v)] = 0;
      if (!moved_vertex_[static_cast<std::size_t>(v)]) {
        moved_vertex_[static_cast<std::size_t>(v)] = 1;
        ++moved_vertices_;
      }
      for (int e = vertex_start_[static_cast<std::size_t>(v)]; e < vertex_start_[static_cast<std::size_t>(v) + 1];
           ++e) {
        const int f = vertex_triangles_[static_cast<std::size_t>(e)];
        if (!step_triangle_[static_cast<std::size_t>(f)]) {
          step_triangle_[static_cast<std::size_t>(f)] = 1;
          step_triangles_.push_back(f);
        }
        if (!moved_triangle_[static_cast<std::size_t>(f)]) {
          moved_triangle_[static_cast<std::size_t>(f)] = 1;
          moved_triangles_.push_back(f);
        }
      }
    }
    step_vertices_.clear();
    for (int f : step_triangles_) {
      for (int k = 0; k < 3; ++k) {
        const int v = triangles_(f, k);
        if (!step_vertex_[static_cast<std::size_t>(v)]) {
          step_vertex_[static_cast<std::size_t>(v)] = 1;
          step_vertices_.push_back(v);
        }
      }
    }
    for (int v : step_vertices_) {
      vertex_normal(skin, v);
      step_vertex_[static_cast<std::size_t>(v)] = 0;
    }
    step_vertices_.clear();
  }
  stats_.moved_vertices = moved_vertices_;
  for (const Eigen::Vector3d& shift : shift_) stats_.max_hand_shift = std::max(stats_.max_hand_shift, shift.norm());
  if (normals_fresh) {
    stats_.max_push = *std::max_element(total_.begin(), total_.end());
    stats_.max_move = (skin - start_).rowwise().norm().maxCoeff();
  }
}

}  // namespace osimskin::deform
