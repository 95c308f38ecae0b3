#include "osimskin/geometry/self_intersection.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Geometry>

namespace osimskin::geometry {

namespace {

constexpr double kRelativeTolerance = 1e-12;

// Möller's interval of one triangle on the planes' intersection line: vv are the corners'
// projections onto the line, d their signed distances to the other triangle's plane (not all 0).
void line_interval(const double vv[3], const double d[3], double& t0, double& t1) {
  auto isect = [&](int i0, int i1, int i2) {  // corner i0 alone on its side
    t0 = vv[i0] + (vv[i1] - vv[i0]) * d[i0] / (d[i0] - d[i1]);
    t1 = vv[i0] + (vv[i2] - vv[i0]) * d[i0] / (d[i0] - d[i2]);
  };
  if (d[0] * d[1] > 0.0) isect(2, 0, 1);
  else if (d[0] * d[2] > 0.0) isect(1, 0, 2);
  else if (d[1] * d[2] > 0.0 || d[0] != 0.0) isect(0, 1, 2);
  else if (d[1] != 0.0) isect(1, 0, 2);
  else isect(2, 0, 1);
  if (t0 > t1) std::swap(t0, t1);
}

double orient2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

bool on_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  return std::min(a.x(), b.x()) <= p.x() && p.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= p.y() &&
         p.y() <= std::max(a.y(), b.y());
}

bool segments_intersect(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                        const Eigen::Vector2d& d) {
  const double o1 = orient2(a, b, c), o2 = orient2(a, b, d), o3 = orient2(c, d, a), o4 = orient2(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return (o1 == 0 && on_segment(a, b, c)) || (o2 == 0 && on_segment(a, b, d)) || (o3 == 0 && on_segment(c, d, a)) ||
         (o4 == 0 && on_segment(c, d, b));
}

bool point_in_triangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const Eigen::Vector2d& c) {
  const double d1 = orient2(a, b, p), d2 = orient2(b, c, p), d3 = orient2(c, a, p);
  const bool neg = d1 < 0 || d2 < 0 || d3<0, pos = d1> 0 || d2 > 0 || d3 > 0;
  return !(neg && pos);
}

bool coplanar_intersect(const Eigen::Vector3d& n, const std::array<Eigen::Vector3d, 3>& p,
                        const std::array<Eigen::Vector3d, 3>& q) {
  int drop = 0;
  n.cwiseAbs().maxCoeff(&drop);
  const int i0 = (drop + 1) % 3, i1 = (drop + 2) % 3;
  std::array<Eigen::Vector2d, 3> a, b;
  for (int k = 0; k < 3; ++k) {
    a[static_cast<std::size_t>(k)] = {p[static_cast<std::size_t>(k)][i0], p[static_cast<std::size_t>(k)][i1]};
    b[static_cast<std::size_t>(k)] = {q[static_cast<std::size_t>(k)][i0], q[static_cast<std::size_t>(k)][i1]};
  }
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j)
      if (segments_intersect(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3])) return true;
  return point_in_triangle(a[0], b[0], b[1], b[2]) || point_in_triangle(b[0], a[0], a[1], a[2]);
}

}  // namespace

bool triangles_intersect(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                         const Eigen::Vector3d& q0, const Eigen::Vector3d& q1, const Eigen::Vector3d& q2) {
  const Eigen::Vector3d n1 = (p1 - p0).cross(p2 - p0), n2 = (q1 - q0).cross(q2 - q0);
  const double len1 = n1.norm(), len2 = n2.norm();
  if (len1 == 0.0 || len2 == 0.0) return false;  // degenerate triangles are not counted
  Eigen::AlignedBox3d box(p0);
  for (const auto* v : {&p1, &p2, &q0, &q1, &q2}) box.extend(*v);
  const double size = box.diagonal().norm();

  double dp[3] = {n2.dot(p0 - q0), n2.dot(p1 - q0), n2.dot(p2 - q0)};
  for (double& d : dp)
    if (std::abs(d) <= kRelativeTolerance * len2 * size) d = 0.0;
  if ((dp[0] > 0 && dp[1] > 0 && dp[2] > 0) || (dp[0] < 0 && dp[1] < 0 && dp[2] < 0)) return false;

  double dq[3] = {n1.dot(q0 - p0), n1.dot(q1 - p0), n1.dot(q2 - p0)};
  for (double& d : dq)
    if (std::abs(d) <= kRelativeTolerance * len1 * size) d = 0.0;
  if ((dq[0] > 0 && dq[1] > 0 && dq[2] > 0) || (dq[0] < 0 && dq[1] < 0 && dq[2] < 0)) return false;

  if ((dp[0] == 0.0 && dp[1] == 0.0 && dp[2] == 0.0) || (dq[0] == 0.0 && dq[1] == 0.0 && dq[2] == 0.0))
    return coplanar_intersect(n1, {p0, p1, p2}, {q0, q1, q2});

  const Eigen::Vector3d line = n1.cross(n2);
  int axis = 0;
  line.cwiseAbs().maxCoeff(&axis);
  const double vp[3] = {p0[axis], p1[axis], p2[axis]}, vq[3] = {q0[axis], q1[axis], q2[axis]};
  double a0, a1, b0, b1;
  line_interval(vp, dp, a0, a1);
  line_interval(vq, dq, b0, b1);
  return !(a1 < b0 || b1 < a0);
}

void SelfIntersectionTree::build(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles) {
  const Eigen::Index nv = vertices.rows(), nf = triangles.rows();
  for (Eigen::Index f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c)
      if (triangles(f, c) < 0 || triangles(f, c) >= nv)
        throw std::invalid_argument(
            fmt::format("count_self_intersections: triangle {} names vertex {}, but there are "
                        "{} vertices",
                        f, triangles(f, c), nv));
  triangles_ = triangles;
  vertex_count_ = nv;
  boxes_.resize(static_cast<std::size_t>(nf));
  std::vector<Eigen::Vector3d> centres(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) {
    boxes_[static_cast<std::size_t>(f)] = triangle_box(vertices, f);
    centres[static_cast<std::size_t>(f)] = boxes_[static_cast<std::size_t>(f)].center();
  }
  // Median-split over triangle indices; leaves hold up to 4 triangles. Children always come
  // after their parent in nodes_, so refit() can run backwards.
  order_.resize(static_cast<std::size_t>(nf));
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.clear();
  if (nf == 0) return;
  nodes_.reserve(static_cast<std::size_t>(nf / 2 + 1) * 2);
  struct Task {
    int node, begin, end;
  };
  std::vector<Task> tasks;
  nodes_.push_back({});
  tasks.push_back({0, 0, static_cast<int>(nf)});
  while (!tasks.empty()) {
    const Task t = tasks.back();
    tasks.pop_back();
    Eigen::AlignedBox3d box;
    for (int i = t.begin; i < t.end; ++i)
      box.extend(boxes_[static_cast<std::size_t>(order_[static_cast<std::size_t>(i)])]);
    Node& node = nodes_[static_cast<std::size_t>(t.node)];
    node.box = box;
    node.begin = t.begin;
    node.end = t.end;
    if (t.end - t.begin <= 4) continue;
    int axis = 0;
    box.diagonal().maxCoeff(&axis);
    const int mid = (t.begin + t.end) / 2;
    std::nth_element(order_.begin() + t.begin, order_.begin() + mid, order_.begin() + t.end, [&](int a, int b) {
      return centres[static_cast<std::size_t>(a)][axis] < centres[static_cast<std::size_t>(b)][axis];
    });
    const int l = static_cast<int>(nodes_.size());
    nodes_[static_cast<std::size_t>(t.node)].left = l;
    nodes_[static_cast<std::size_t>(t.node)].right = l + 1;
    nodes_.push_back({});
    nodes_.push_back({});
    tasks.push_back({l, t.begin, mid});
    tasks.push_back({l + 1, mid, t.end});
  }
  member_.assign(static_cast<std::size_t>(nf), 0);
  parent_.assign(nodes_.size(), -1);
  leaf_of_.assign(static_cast<std::size_t>(nf), -1);
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& node = nodes_[i];
    if (node.left >= 0) {
      parent_[static_cast<std::size_t>(node.left)] = static_cast<int>(i);
      parent_[static_cast<std::size_t>(node.right)] = static_cast<int>(i);
    } else {
      for (int k = node.begin; k < node.end; ++k)
        leaf_of_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])] = static_cast<int>(i);
    }
  }
}

Eigen::AlignedBox3d SelfIntersectionTree::triangle_box(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Index f) const {
  Eigen::AlignedBox3d b(vertices.row(triangles_(f, 0)).transpose());
  b.extend(vertices.row(triangles_(f, 1)).transpose());
  b.extend(vertices.row(triangles_(f, 2)).transpose());
  return b;
}

void SelfIntersectionTree::refit(Eigen::Ref<const MatrixX3dR> vertices) {
  if (vertices.rows() != vertex_count_)
    throw std::invalid_argument("SelfIntersectionTree::refit: another vertex count than at build");
  for (Eigen::Index f = 0; f < triangles_.rows(); ++f) boxes_[static_cast<std::size_t>(f)] = triangle_box(vertices, f);
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    Node& node = nodes_[i];
    if (node.left < 0) {
      node.box.setEmpty();
      for (int k = node.begin; k < node.end; ++k)
        node.box.extend(boxes_[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])]);
    } else {
      node.box =
          nodes_[static_cast<std::size_t>(node.left)].box.merged(nodes_[static_cast<std::size_t>(node.right)].box);
    }
  }
}

void SelfIntersectionTree::check_groups(std::span<const int> groups) const {
  if (!groups.empty() && groups.size() != static_cast<std::size_t>(triangles_.rows())) {
    throw std::invalid_argument("SelfIntersectionTree: groups needs one entry per triangle");
  }
}

void SelfIntersectionTree::refit(Eigen::Ref<const MatrixX3dR> vertices, std::span<const int> moved) {
  if (vertices.rows() != vertex_count_)
    throw std::invalid_argument("SelfIntersectionTree::refit: another vertex count than at build");
  for (int f : moved) {
    const Eigen::AlignedBox3d box = triangle_box(vertices, f);
    boxes_[static_cast<std::size_t>(f)] = box;
    for (int node = leaf_of_[static_cast<std::size_t>(f)]; node >= 0; node = parent_[static_cast<std::size_t>(node)]) {
      Eigen::AlignedBox3d& b = nodes_[static_cast<std::size_t>(node)].box;
      if (b.contains(box)) break;
      b.extend(box);
    }
  }
}

void SelfIntersectionTree::test_pair(Eigen::Ref<const MatrixX3dR> vertices, int f, int g,
                                     std::span<const int> groups) const {
  if (!groups.empty() && groups[static_cast<std::size_t>(f)] >= 0 &&
      groups[static_cast<std::size_t>(f)] == groups[static_cast<std::size_t>(g)])
    return;
  if (!boxes_[static_cast<std::size_t>(f)].intersects(boxes_[static_cast<std::size_t>(g)])) return;
  const int fa = triangles_(f, 0), fb = triangles_(f, 1), fc = triangles_(f, 2);
  const int ga = triangles_(g, 0), gb = triangles_(g, 1), gc = triangles_(g, 2);
  if (ga == fa || ga == fb || ga == fc || gb == fa || gb == fb || gb == fc || gc == fa || gc == fb || gc == fc) return;
  auto corner = [&](int t, int c) -> Eigen::Vector3d { return vertices.row(triangles_(t, c)).transpose(); };
  if (!triangles_intersect(corner(f, 0), corner(f, 1), corner(f, 2), corner(g, 0), corner(g, 1), corner(g, 2))) return;
  found_.emplace_back(std::min(f, g), std::max(f, g));
}

void SelfIntersectionTree::mark_node_groups(std::span<const int> groups) const {
  // A node's group: its triangles' one group, or -1 (bottom up: children come after parents).
  node_group_.assign(nodes_.size(), -1);
  if (groups.empty()) return;
  for (std::size_t i = nodes_.size(); i-- > 0;) {
    const Node& node = nodes_[i];
    int group = -1;
    if (node.left < 0) {
      group = groups[static_cast<std::size_t>(order_[static_cast<std::size_t>(node.begin)])];
      for (int k = node.begin + 1; k < node.end && group >= 0; ++k) {
        if (groups[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])] != group) group = -1;
      }
    } else if (node_group_[static_cast<std::size_t>(node.left)] == node_group_[static_cast<std::size_t>(node.right)]) {
      group = node_group_[static_cast<std::size_t>(node.left)];
    }
    node_group_[i] = group;
  }
}

bool SelfIntersectionTree::within_one_group(int a, int b) const {
  const int group = node_group_[static_cast<std::size_t>(a)];
  return group >= 0 && group == node_group_[static_cast<std::size_t>(b)];
}

template <class Skip, class Test>
void SelfIntersectionTree::traverse(Skip&& skip, Test&& test) const {
  // The tree against itself (node pairs, each unordered pair of triangles met once): a node with
  // itself is its children each with itself and with each other; two nodes whose boxes meet
  // are the larger one's children against the other.
  if (nodes_.empty()) return;
  node_pairs_.assign(1, {0, 0});
  while (!node_pairs_.empty()) {
    const auto [a, b] = node_pairs_.back();
    node_pairs_.pop_back();
    if (skip(a, b)) continue;
    const Node& na = nodes_[static_cast<std::size_t>(a)];
    const Node& nb = nodes_[static_cast<std::size_t>(b)];
    if (a == b) {
      if (na.left < 0) {
        for (int i = na.begin; i < na.end; ++i)
          for (int k = i + 1; k < na.end; ++k)
            test(order_[static_cast<std::size_t>(i)], order_[static_cast<std::size_t>(k)]);
      } else {
        node_pairs_.push_back({na.left, na.left});
        node_pairs_.push_back({na.right, na.right});
        node_pairs_.push_back({na.left, na.right});
      }
      continue;
    }
    if (!na.box.intersects(nb.box)) continue;
    if (na.left < 0 && nb.left < 0) {
      for (int i = na.begin; i < na.end; ++i)
        for (int k = nb.begin; k < nb.end; ++k)
          test(order_[static_cast<std::size_t>(i)], order_[static_cast<std::size_t>(k)]);
    } else if (nb.left < 0 || (na.left >= 0 && na.end - na.begin >= nb.end - nb.begin)) {
      node_pairs_.push_back({na.left, b});
      node_pairs_.push_back({na.right, b});
    } else {
      node_pairs_.push_back({a, nb.left});
      node_pairs_.push_back({a, nb.right});
    }
  }
}

std::size_t SelfIntersectionTree::all_pairs(Eigen::Ref<const MatrixX3dR> vertices,
                                            std::vector<std::pair<int, int>>* pairs,
                                            std::span<const int> groups) const {
  check_groups(groups);
  found_.clear();
  mark_node_groups(groups);
  traverse([&](int a, int b) { return within_one_group(a, b); },
           [&](int f, int g) { test_pair(vertices, f, g, groups); });
  std::sort(found_.begin(), found_.end());
  if (pairs) *pairs = found_;
  return found_.size();
}

std::size_t SelfIntersectionTree::pairs_with(Eigen::Ref<const MatrixX3dR> vertices, std::span<const int> query,
                                             std::vector<std::pair<int, int>>& pairs,
                                             std::span<const int> groups) const {
  check_groups(groups);
  found_.clear();
  // The same traversal, through the nodes that hold a queried triangle only (marked from its leaf
  // up), testing the pairs with one: a large query (an arm that moved) costs one walk, not one
  // per triangle.
  dirty_.assign(nodes_.size(), 0);
  for (int f : query) {
    member_[static_cast<std::size_t>(f)] = 1;
    for (int node = leaf_of_[static_cast<std::size_t>(f)]; node >= 0 && !dirty_[static_cast<std::size_t>(node)];
         node = parent_[static_cast<std::size_t>(node)]) {
      dirty_[static_cast<std::size_t>(node)] = 1;
    }
  }
  mark_node_groups(groups);
  traverse(
      [&](int a, int b) {
        return (!dirty_[static_cast<std::size_t>(a)] && !dirty_[static_cast<std::size_t>(b)]) || within_one_group(a, b);
      },
      [&](int f, int g) {
        if (member_[static_cast<std::size_t>(f)] || member_[static_cast<std::size_t>(g)])
          test_pair(vertices, f, g, groups);
      });
  for (int f : query) member_[static_cast<std::size_t>(f)] = 0;
  std::sort(found_.begin(), found_.end());
  pairs = found_;
  return found_.size();
}

std::size_t count_self_intersections(Eigen::Ref<const MatrixX3dR> vertices, Eigen::Ref<const MatrixX3iR> triangles,
                                     std::vector<std::pair<int, int>>* pairs) {
  if (pairs) pairs->clear();
  SelfIntersectionTree tree;
  tree.build(vertices, triangles);
  if (triangles.rows() < 2) return 0;
  return tree.all_pairs(vertices, pairs);
}

}  // namespace osimskin::geometry
