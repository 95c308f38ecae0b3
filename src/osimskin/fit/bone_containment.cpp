#include "osimskin/fit/bone_containment.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "osimskin/core/error.hpp"
#include "osimskin/core/parse.hpp"
#include "osimskin/geometry/surface_distance.hpp"
#include "osimskin/io/geometry_lookup.hpp"
#include "osimskin/io/mesh.hpp"

namespace osimskin::fit {

namespace {
double margin_of(std::string_view original) {
  const std::string name = ascii_lower(original);
  // Bones close under the skin: the skull and jaw (thin scalp and face), the shin, kneecap,
  // ankle and foot, the forearm and the collarbone.
  for (const char* w : {"skull", "jaw", "mandib", "head", "cranium", "patella", "tibia", "fibula", "talus", "calcn",
                        "foot", "toe", "ulna", "radius", "clavic"}) {
    if (name.find(w) != std::string::npos) return 0.004;
  }
  // The sacrum's back lies at the floor of the buttocks' cleft: held deeper, the floor is pushed
  // out through the cleft's sides (4 mm: 10-11 crossing pairs at rest).
  if (name.find("sacrum") != std::string::npos) return 0.001;
  return 0.01;
}
}  // namespace

BoneVertices load_bone_vertices(const osim::Model& model, const std::filesystem::path& data_dir,
                                const std::vector<int>* bodies) {
  BoneVertices out;
  out.points.resize(model.bodies.size());
  out.margin.resize(model.bodies.size());
  std::vector<char> wanted(model.bodies.size(), bodies == nullptr ? 1 : 0);
  if (bodies != nullptr) {
    for (int b : *bodies) {
      if (b >= 0 && b < static_cast<int>(model.bodies.size())) wanted[static_cast<std::size_t>(b)] = 1;
    }
  }
  for (std::size_t b = 0; b < model.bodies.size(); ++b) {
    if (!wanted[b]) continue;
    for (const auto& g : model.bodies[b].geometry) {
      if (!g.visible) continue;  // hidden geometry (a phantom scapula block) is no bone
      const auto file = io::find_geometry_file(g.mesh_file, model.file.parent_path(), {}, data_dir);
      if (!file) continue;
      try {
        const auto mesh = io::read_mesh(*file);
        const double m = margin_of(g.mesh_file);
        for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
          out.points[b].push_back(g.offset.apply(mesh.vertices.row(v).transpose().cwiseProduct(g.scale_factors)));
          out.margin[b].push_back(m);
        }
      } catch (const InputError&) {
        // An unreadable bone mesh only leaves its bone out.
      }
    }
  }
  return out;
}

BoneCloud sample_bone_cloud(const BoneVertices& vertices, const std::vector<int>& bodies, std::size_t per_body,
                            double body_weight) {
  BoneCloud cloud;
  for (int b : bodies) {
    if (b <= 0 || b >= static_cast<int>(vertices.points.size())) continue;
    const auto& points = vertices.points[static_cast<std::size_t>(b)];
    const auto& margin = vertices.margin[static_cast<std::size_t>(b)];
    if (points.empty()) continue;
    const std::size_t step = std::max<std::size_t>(1, (points.size() + per_body - 1) / per_body);
    const std::size_t n = (points.size() + step - 1) / step;
    for (std::size_t i = 0; i < points.size(); i += step) {
      cloud.body.push_back(b);
      cloud.local.push_back(points[i]);
      cloud.margin.push_back(margin[i]);
      cloud.weight.push_back(body_weight / static_cast<double>(n));
    }
  }
  return cloud;
}

BoneCloud load_bone_cloud(const osim::Model& model, const std::vector<int>& bodies,
                          const std::filesystem::path& data_dir, std::size_t per_body, double body_weight) {
  return sample_bone_cloud(load_bone_vertices(model, data_dir, &bodies), bodies, per_body, body_weight);
}

SkinProximity::SkinProximity(const MatrixX3dR& vertices, const MatrixX3iR& triangles)
    : v_(vertices), f_(triangles), n_(MatrixX3dR::Zero(vertices.rows(), 3)), tester_(vertices, triangles) {
  vt_start_.assign(static_cast<std::size_t>(vertices.rows()) + 1, 0);
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) ++vt_start_[static_cast<std::size_t>(triangles(f, k)) + 1];
  }
  for (std::size_t v = 0; v + 1 < vt_start_.size(); ++v) vt_start_[v + 1] += vt_start_[v];
  vt_items_.resize(static_cast<std::size_t>(vt_start_.back()));
  {
    std::vector<int> fill(vt_start_.begin(), vt_start_.end() - 1);
    for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
      for (int k = 0; k < 3; ++k)
        vt_items_[static_cast<std::size_t>(fill[static_cast<std::size_t>(triangles(f, k))]++)] = static_cast<int>(f);
    }
  }
  for (Eigen::Index f = 0; f < triangles.rows(); ++f) {
    const Eigen::Vector3d a = v_.row(triangles(f, 0)), b = v_.row(triangles(f, 1)), c = v_.row(triangles(f, 2));
    const Eigen::Vector3d an = (b - a).cross(c - a);  // twice the area, outward for outward winding
    for (int k = 0; k < 3; ++k) n_.row(triangles(f, k)) += an.transpose();
  }
  for (Eigen::Index v = 0; v < n_.rows(); ++v) {
    const double l = n_.row(v).norm();
    if (l > 0) n_.row(v) /= l;
  }
  if (v_.rows() == 0) return;
  lo_ = v_.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = v_.colwise().maxCoeff().transpose();
  for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo_[k]) / cell_)) + 1);
  const std::size_t cells = static_cast<std::size_t>(dims_.prod());
  start_.assign(cells + 1, 0);
  std::vector<int> cell_of(static_cast<std::size_t>(v_.rows()));
  for (Eigen::Index v = 0; v < v_.rows(); ++v) {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<int>((v_(v, k) - lo_[k]) / cell_), 0, dims_[k] - 1);
    cell_of[static_cast<std::size_t>(v)] = (c.z() * dims_.y() + c.y()) * dims_.x() + c.x();
    ++start_[static_cast<std::size_t>(cell_of[static_cast<std::size_t>(v)]) + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  items_.resize(static_cast<std::size_t>(v_.rows()));
  std::vector<int> fill(start_.begin(), start_.end() - 1);
  for (Eigen::Index v = 0; v < v_.rows(); ++v)
    items_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[static_cast<std::size_t>(v)])]++)] =
        static_cast<int>(v);
}

int SkinProximity::nearest_vertex(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::floor((p[k] - lo_[k]) / cell_));
  int best = -1;
  double best_d2 = 1e300;
  // Rings of cells outward until the best found is nearer than the next ring can be.
  const int max_ring = dims_.maxCoeff();
  for (int ring = 0; ring <= max_ring; ++ring) {
    for (int z = c.z() - ring; z <= c.z() + ring; ++z) {
      if (z < 0 || z >= dims_.z()) continue;
      for (int y = c.y() - ring; y <= c.y() + ring; ++y) {
        if (y < 0 || y >= dims_.y()) continue;
        for (int x = c.x() - ring; x <= c.x() + ring; ++x) {
          if (x < 0 || x >= dims_.x()) continue;
          if (std::max({std::abs(x - c.x()), std::abs(y - c.y()), std::abs(z - c.z())}) != ring) continue;
          const int cell = (z * dims_.y() + y) * dims_.x() + x;
          for (int i = start_[static_cast<std::size_t>(cell)]; i < start_[static_cast<std::size_t>(cell) + 1]; ++i) {
            const int v = items_[static_cast<std::size_t>(i)];
            const double d2 = (v_.row(v).transpose() - p).squaredNorm();
            if (d2 < best_d2) {
              best_d2 = d2;
              best = v;
            }
          }
        }
      }
    }
    if (best >= 0 && std::sqrt(best_d2) <= ring * cell_) break;
  }
  return best;
}

geometry::SurfacePoint SkinProximity::closest_point(const Eigen::Vector3d& p) const {
  geometry::SurfacePoint best;
  best.distance = 1e300;
  const int v0 = nearest_vertex(p);
  if (v0 < 0) return best;
  std::vector<int> ring{v0}, tris;
  for (int depth = 0; depth < 2; ++depth) {
    const std::size_t n = ring.size();
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = vt_start_[static_cast<std::size_t>(ring[i])]; k < vt_start_[static_cast<std::size_t>(ring[i]) + 1];
           ++k) {
        const int f = vt_items_[static_cast<std::size_t>(k)];
        for (int c = 0; c < 3; ++c) ring.push_back(f_(f, c));
      }
    }
    std::sort(ring.begin(), ring.end());
    ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
  }
  for (int v : ring) {
    for (int k = vt_start_[static_cast<std::size_t>(v)]; k < vt_start_[static_cast<std::size_t>(v) + 1]; ++k)
      tris.push_back(vt_items_[static_cast<std::size_t>(k)]);
  }
  std::sort(tris.begin(), tris.end());
  tris.erase(std::unique(tris.begin(), tris.end()), tris.end());
  for (int f : tris) {
    Eigen::Vector3d bc;
    const Eigen::Vector3d q = geometry::closest_point_on_triangle(
        p, v_.row(f_(f, 0)).transpose(), v_.row(f_(f, 1)).transpose(), v_.row(f_(f, 2)).transpose(), &bc);
    const double d = (q - p).norm();
    if (d < best.distance) {
      best.distance = d;
      best.point = q;
      best.triangle = f;
      best.barycentric = bc;
    }
  }
  return best;
}

double SkinProximity::signed_distance(const Eigen::Vector3d& p, Eigen::Vector3d* normal) const {
  const int v = nearest_vertex(p);
  if (v < 0) return 0.0;
  const Eigen::Vector3d n = n_.row(v).transpose();
  if (normal) *normal = n;
  const Eigen::Vector3d d = p - v_.row(v).transpose();
  const double plane = d.dot(n);
  if (tester_.inside(p)) return -std::min(std::abs(plane), d.norm());
  return plane > 0.0 ? plane : d.norm();
}

std::vector<BoneTarget> bone_targets(const BoneCloud& cloud, const SkinProximity& skin,
                                     const std::vector<RigidTransform>& x) {
  std::vector<BoneTarget> out;
  for (std::size_t i = 0; i < cloud.body.size(); ++i) {
    const Eigen::Vector3d p = x[static_cast<std::size_t>(cloud.body[i])].apply(cloud.local[i]);
    Eigen::Vector3d n;
    const double s = skin.signed_distance(p, &n);
    if (s <= -cloud.margin[i]) continue;
    out.push_back({static_cast<int>(i), p - (s + cloud.margin[i]) * n});
  }
  return out;
}

double bone_inside_share(const BoneCloud& cloud, const SkinProximity& skin, const std::vector<RigidTransform>& x) {
  if (cloud.empty()) return 1.0;
  std::size_t in = 0;
  for (std::size_t i = 0; i < cloud.body.size(); ++i)
    in += skin.inside(x[static_cast<std::size_t>(cloud.body[i])].apply(cloud.local[i]));
  return static_cast<double>(in) / static_cast<double>(cloud.body.size());
}

PartCorrection fit_part_to_bones(const MatrixX3dR& vertices, const MatrixX3iR& triangles,
                                 const std::vector<double>& part_weight, const Eigen::Vector3d& pivot,
                                 const BoneCloud& cloud, const std::vector<RigidTransform>& x_bodies,
                                 const std::vector<Eigen::Vector3d>& markers) {
  PartCorrection t;
  t.pivot = pivot;
  if (cloud.empty() && markers.empty()) return t;
  // The samples and markers the part owns: those whose nearest skin lies mostly on it.
  std::vector<Eigen::Vector3d> bone_points;
  std::vector<double> bone_margin, bone_weight;
  std::vector<Eigen::Vector3d> own_markers;
  {
    const SkinProximity skin(vertices, triangles);
    for (std::size_t i = 0; i < cloud.body.size(); ++i) {
      const Eigen::Vector3d p = x_bodies[static_cast<std::size_t>(cloud.body[i])].apply(cloud.local[i]);
      const int k = skin.nearest_vertex(p);
      if (k < 0 || part_weight[static_cast<std::size_t>(k)] < 0.5) continue;
      bone_points.push_back(p);
      bone_margin.push_back(cloud.margin[i]);
    }
    if (bone_points.size() < 20) return t;
    for (const auto& m : markers) {
      const geometry::SurfacePoint sp = skin.closest_point(m);
      if (sp.triangle < 0) continue;
      double w = 0.0;
      for (int k = 0; k < 3; ++k)
        w += sp.barycentric[k] * part_weight[static_cast<std::size_t>(triangles(sp.triangle, k))];
      if (w > 0.5) own_markers.push_back(m);
    }
  }
  const double w_bone = 8.0 / static_cast<double>(bone_points.size());  // all samples together: 8 markers' worth
  // Parameters: rotation vector, translation, scale; kept near zero.
  Eigen::Matrix<double, 7, 1> theta = Eigen::Matrix<double, 7, 1>::Zero();
  const Eigen::Matrix<double, 7, 1> reg =
      (Eigen::Matrix<double, 7, 1>() << 0.05, 0.05, 0.05, 0.3, 0.3, 0.3, 0.2).finished();
  MatrixX3dR v = vertices;
  auto build = [&](const Eigen::Matrix<double, 7, 1>& th) {
    PartCorrection c;
    c.pivot = pivot;
    const double angle = th.head<3>().norm();
    c.rotation =
        angle > 1e-12 ? Eigen::AngleAxisd(angle, th.head<3>() / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    c.translation = th.segment<3>(3);
    c.scale = th[6];
    return c;
  };
  for (int round = 0; round < 6; ++round) {
    const PartCorrection c = build(theta);
    for (Eigen::Index i = 0; i < v.rows(); ++i) {
      const double w = part_weight[static_cast<std::size_t>(i)];
      if (w <= 0.0) continue;
      const Eigen::Vector3d p = vertices.row(i).transpose();
      v.row(i) = (p + w * (c.apply(p) - p)).transpose();
    }
    const SkinProximity skin(v, triangles);
    Eigen::Matrix<double, 7, 7> a = Eigen::Matrix<double, 7, 7>::Zero();
    Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
    // A residual r + row . delta, at weight wt.
    auto add = [&](double r, const Eigen::Vector3d& at, const Eigen::Vector3d& n, double w_part, double wt) {
      Eigen::Matrix<double, 1, 7> row;
      const Eigen::Vector3d d = at - pivot;
      row.head<3>() = -w_part * d.cross(n).transpose();  // n . (omega x d) = omega . (d x n)
      row.segment<3>(3) = -w_part * n.transpose();
      row[6] = -w_part * n.dot(d);
      a += wt * row.transpose() * row;
      g += wt * row.transpose() * r;
    };
    for (std::size_t i = 0; i < bone_points.size(); ++i) {
      Eigen::Vector3d n;
      const double s = skin.signed_distance(bone_points[i], &n);
      if (s <= -bone_margin[i]) continue;
      const int k = skin.nearest_vertex(bone_points[i]);
      add(s + bone_margin[i], v.row(k).transpose(), n, part_weight[static_cast<std::size_t>(k)], w_bone);
    }
    for (const auto& m : own_markers) {
      const geometry::SurfacePoint sp = skin.closest_point(m);
      if (sp.triangle < 0) continue;
      const Eigen::Vector3d diff = m - sp.point;
      const double dist = diff.norm();
      if (dist < 1e-9) continue;
      const double sd = skin.inside(m) ? -dist : dist;
      const Eigen::Vector3d n = diff / dist * (sd < 0 ? -1.0 : 1.0);  // outward
      double w = 0.0;
      for (int k = 0; k < 3; ++k)
        w += sp.barycentric[k] * part_weight[static_cast<std::size_t>(triangles(sp.triangle, k))];
      add(sd, sp.point, n, w, 1.0);
    }
    for (int k = 0; k < 7; ++k) {
      a(k, k) += reg[k] * reg[k];
      g[k] += reg[k] * reg[k] * theta[k];
    }
    const Eigen::Matrix<double, 7, 1> delta = a.ldlt().solve(-g);
    theta += delta;
    if (delta.norm() < 1e-5) break;
  }
  return build(theta);
}

}  // namespace osimskin::fit
