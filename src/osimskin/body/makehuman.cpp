// The MakeHuman shape space: target weights from the sliders (and their derivatives), the
// shaped mesh, its instantiation as a BodyTemplate in OpenSim units and axes, and the shape
// Jacobian for least-squares fits. Reading the assets: makehuman_assets.cpp, makehuman_cache.cpp.
#include "osimskin/body/makehuman.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "osimskin/core/error.hpp"

namespace osimskin::body {

namespace {

constexpr int kMacroParameters = 9;  // gender age muscle weight height proportions african asian caucasian
enum Param { pGender = 0, pAge, pMuscle, pWeight, pHeight, pProportions, pAfrican, pAsian, pCaucasian };

struct Factor {
  double value;
  double derivative;  // d value / d parameter (mean of the one-sided ones at a kink)
};

// max(0, 2v - 1) and max(0, 1 - 2v) with their derivatives.
Factor upper(double v) { return {std::max(0.0, 2 * v - 1), v > 0.5 ? 2.0 : v < 0.5 ? 0.0 : 1.0}; }
Factor lower(double v) { return {std::max(0.0, 1 - 2 * v), v < 0.5 ? -2.0 : v > 0.5 ? 0.0 : -1.0}; }
Factor level(double v, int which) {  // 0 min, 1 average, 2 max
  const Factor lo = lower(v), hi = upper(v);
  if (which == 0) return lo;
  if (which == 2) return hi;
  return {1.0 - lo.value - hi.value, -lo.derivative - hi.derivative};
}
Factor gender_factor(double g, int which) { return which == 1 ? Factor{g, 1.0} : Factor{1.0 - g, -1.0}; }
Factor age_factor(double a, int which) {
  // Only young and old targets exist: young = 1 below 25 years (a < 0.5).
  const Factor old = a >= 0.5 ? Factor{2 * a - 1, a > 0.5 ? 2.0 : 1.0} : Factor{0.0, 0.0};
  return which == 1 ? old : Factor{1.0 - old.value, -old.derivative};
}

void check_range(const char* name, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi)) {
    throw InputError("", "", fmt::format("shape parameter {} = {} is outside [{}, {}]", name, v, lo, hi));
  }
}

std::vector<double> measure_values(const MakeHumanAssets& a, const ShapeParameters& s) {
  std::vector<double> values(a.measure_names.size(), 0.0);
  for (const auto& [name, v] : s.measures) {
    const int m = a.measure_index(name);
    if (m < 0) {
      std::string known;
      for (const auto& n : a.measure_names) known += (known.empty() ? "" : ", ") + n;
      throw InputError("", "", fmt::format("unknown measure \"{}\" (known: {})", name, known));
    }
    check_range(("measure " + name).c_str(), v, -1.0, 1.0);
    values[static_cast<std::size_t>(m)] = v;
  }
  return values;
}

void check_shape(const ShapeParameters& s) {
  check_range("gender", s.gender, 0, 1);
  check_range("age", s.age, 0, 1);
  check_range("muscle", s.muscle, 0, 1);
  check_range("weight", s.weight, 0, 1);
  check_range("height", s.height, 0, 1);
  check_range("proportions", s.proportions, 0, 1);
  check_range("african", s.african, 0, 1);
  check_range("asian", s.asian, 0, 1);
  check_range("caucasian", s.caucasian, 0, 1);
}

// The factors of one target: (parameter index, factor); measures use index 9 + m.
int target_factors(const TargetFactors& f, const ShapeParameters& s, const std::vector<double>& measures,
                   std::array<std::pair<int, Factor>, 6>& out) {
  using Kind = TargetFactors::Kind;
  int n = 0;
  if (f.kind == Kind::measure) {
    const double v = measures[static_cast<std::size_t>(f.measure)];
    const Factor x = f.direction > 0 ? Factor{std::max(0.0, v), v > 0   ? 1.0
                                                                : v < 0 ? 0.0
                                                                        : 0.5}
                                     : Factor{std::max(0.0, -v), v < 0   ? -1.0
                                                                 : v > 0 ? 0.0
                                                                         : -0.5};
    out[static_cast<std::size_t>(n++)] = {kMacroParameters + f.measure, x};
    return n;
  }
  out[static_cast<std::size_t>(n++)] = {pGender, gender_factor(s.gender, f.gender)};
  out[static_cast<std::size_t>(n++)] = {pAge, age_factor(s.age, f.age)};
  if (f.kind == Kind::ethnic) {
    const double e[3] = {s.african, s.asian, s.caucasian};
    out[static_cast<std::size_t>(n++)] = {pAfrican + f.ethnic, Factor{e[f.ethnic], 1.0}};
    return n;
  }
  out[static_cast<std::size_t>(n++)] = {pMuscle, level(s.muscle, f.muscle)};
  out[static_cast<std::size_t>(n++)] = {pWeight, level(s.weight, f.weight)};
  if (f.kind == Kind::height)
    out[static_cast<std::size_t>(n++)] = {pHeight, f.height == 1 ? upper(s.height) : lower(s.height)};
  if (f.kind == Kind::proportions) {
    out[static_cast<std::size_t>(n++)] = {pProportions,
                                          f.proportions == 1 ? upper(s.proportions) : lower(s.proportions)};
  }
  return n;
}

double product(const std::array<std::pair<int, Factor>, 6>& f, int n, int skip = -1) {
  double w = 1.0;
  for (int i = 0; i < n; ++i) {
    if (i != skip) w *= f[static_cast<std::size_t>(i)].second.value;
  }
  return w;
}

void apply_target(MatrixX3dR& v, const MakeHumanAssets& a, const ShapeTarget& t, double w) {
  const int* idx = a.target_vertices.data() + t.first;
  const float* d = a.target_deltas.data() + 3 * t.first;
  double* out = v.data();
  for (std::size_t i = 0; i < t.count; ++i) {
    double* row = out + 3 * static_cast<std::ptrdiff_t>(idx[i]);
    row[0] += w * static_cast<double>(d[3 * i]);
    row[1] += w * static_cast<double>(d[3 * i + 1]);
    row[2] += w * static_cast<double>(d[3 * i + 2]);
  }
}

MatrixX3dR joint_positions(const MakeHumanAssets& a, const MatrixX3dR& v) {
  MatrixX3dR joints(static_cast<Eigen::Index>(a.joint_names.size()), 3);
  for (std::size_t j = 0; j < a.joint_names.size(); ++j) {
    Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
    const int b = a.joint_offsets[j], e = a.joint_offsets[j + 1];
    for (int k = b; k < e; ++k) sum += v.row(a.joint_vertices[static_cast<std::size_t>(k)]);
    joints.row(static_cast<Eigen::Index>(j)) = sum / static_cast<double>(e - b);
  }
  return joints;
}

Eigen::Vector3d nan3() { return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()); }

}  // namespace

std::vector<double> target_weights(const MakeHumanAssets& a, const ShapeParameters& s) {
  check_shape(s);
  const std::vector<double> measures = measure_values(a, s);
  std::vector<double> w(a.targets.size(), 0.0);
  std::array<std::pair<int, Factor>, 6> f;
  for (std::size_t t = 0; t < a.targets.size(); ++t) {
    const int n = target_factors(a.targets[t].factors, s, measures, f);
    w[t] = product(f, n);
  }
  return w;
}

MatrixX3dR shaped_vertices(const MakeHumanAssets& a, const ShapeParameters& s) {
  const std::vector<double> w = target_weights(a, s);
  MatrixX3dR v = a.base_vertices;
  for (std::size_t t = 0; t < a.targets.size(); ++t) {
    if (w[t] != 0.0) apply_target(v, a, a.targets[t], w[t]);
  }
  return v;
}

BodyTemplate instantiate(const MakeHumanAssets& a, const ShapeParameters& s) {
  const MatrixX3dR v = shaped_vertices(a, s);
  const MatrixX3dR joints_mh = joint_positions(a, v);
  BodyTemplate t;
  t.name = "makehuman";
  t.notes = "MakeHuman hm08 base mesh (CC0) with the default skeleton and skin weights";
  t.vertices.resize(static_cast<Eigen::Index>(a.body_vertices.size()), 3);
  for (std::size_t i = 0; i < a.body_vertices.size(); ++i) {
    t.vertices.row(static_cast<Eigen::Index>(i)) =
        makehuman_to_opensim(v.row(a.body_vertices[i]).transpose()).transpose();
  }
  t.triangles = a.body_triangles;
  std::vector<Eigen::Vector3d> joints(a.joint_names.size());
  t.joints.reserve(a.joint_names.size());
  for (std::size_t j = 0; j < a.joint_names.size(); ++j) {
    joints[j] = makehuman_to_opensim(joints_mh.row(static_cast<Eigen::Index>(j)).transpose());
    t.joints.emplace_back(a.joint_names[j], joints[j]);
  }
  t.bones.reserve(a.bones.size());
  for (const MakeHumanBone& b : a.bones) {
    TemplateBone out;
    out.name = b.name;
    out.parent = b.parent;
    out.head = joints[static_cast<std::size_t>(b.head_joint)];
    out.tail = joints[static_cast<std::size_t>(b.tail_joint)];
    if (b.plane_joints[0] >= 0) {
      // MakeHuman's get_normal and getMatrix: n = (p3 - p2) x (p2 - p1) is the bone's x axis
      // (made perpendicular to the bone), z = n x y.
      const Eigen::Vector3d& p1 = joints[static_cast<std::size_t>(b.plane_joints[0])];
      const Eigen::Vector3d& p2 = joints[static_cast<std::size_t>(b.plane_joints[1])];
      const Eigen::Vector3d& p3 = joints[static_cast<std::size_t>(b.plane_joints[2])];
      const Eigen::Vector3d d1 = p2 - p1, d2 = p3 - p2;
      const Eigen::Vector3d axis = out.tail - out.head;
      const double length = axis.norm();
      if (d1.norm() > 1e-9 && d2.norm() > 1e-9 && length > 1e-9) {
        const Eigen::Vector3d n = d2.normalized().cross(d1.normalized());
        const Eigen::Vector3d z = n.cross(axis / length);
        if (n.norm() > 1e-9 && z.norm() > 1e-9) out.roll_reference = out.head + length * z.normalized();
      }
    }
    if (!out.roll_reference.allFinite()) out.roll_reference = nan3();
    t.bones.push_back(std::move(out));
  }
  t.weights = a.weights;
  return t;
}

std::vector<std::string> shape_parameter_names(const MakeHumanAssets& a) {
  std::vector<std::string> n{"gender",      "age",     "muscle", "weight",   "height",
                             "proportions", "african", "asian",  "caucasian"};
  n.insert(n.end(), a.measure_names.begin(), a.measure_names.end());
  return n;
}

Eigen::VectorXd shape_parameter_vector(const MakeHumanAssets& a, const ShapeParameters& s) {
  const std::vector<double> m = measure_values(a, s);
  Eigen::VectorXd p(kMacroParameters + static_cast<Eigen::Index>(m.size()));
  p.head<kMacroParameters>() << s.gender, s.age, s.muscle, s.weight, s.height, s.proportions, s.african, s.asian,
      s.caucasian;
  for (std::size_t i = 0; i < m.size(); ++i) p(kMacroParameters + static_cast<Eigen::Index>(i)) = m[i];
  return p;
}

ShapeParameters shape_parameters_from_vector(const MakeHumanAssets& a, const Eigen::VectorXd& p) {
  const auto P = kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size());
  if (p.size() != P) {
    throw std::invalid_argument(fmt::format("shape parameter vector has {} entries, expected {}", p.size(), P));
  }
  ShapeParameters s;
  s.gender = p(pGender), s.age = p(pAge), s.muscle = p(pMuscle), s.weight = p(pWeight), s.height = p(pHeight);
  s.proportions = p(pProportions), s.african = p(pAfrican), s.asian = p(pAsian), s.caucasian = p(pCaucasian);
  for (std::size_t i = 0; i < a.measure_names.size(); ++i)
    s.measures[a.measure_names[i]] = p(kMacroParameters + static_cast<Eigen::Index>(i));
  return s;
}

Eigen::VectorXd shape_parameter_lower_bounds(const MakeHumanAssets& a) {
  Eigen::VectorXd lo = Eigen::VectorXd::Zero(kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size()));
  lo.tail(static_cast<Eigen::Index>(a.measure_names.size())).setConstant(-1.0);
  return lo;
}

Eigen::VectorXd shape_parameter_upper_bounds(const MakeHumanAssets& a) {
  return Eigen::VectorXd::Ones(kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size()));
}

ShapeLinearization linearize_shape(const MakeHumanAssets& a, const ShapeParameters& s) {
  check_shape(s);
  const std::vector<double> measures = measure_values(a, s);
  const auto P = kMacroParameters + static_cast<Eigen::Index>(a.measure_names.size());
  const auto N = a.base_vertices.rows();
  // d(base vertex coordinate)/d(parameter), MakeHuman axes, dm: row-major so that one target
  // entry updates P contiguous numbers.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> D =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(3 * N, P);
  MatrixX3dR v = a.base_vertices;
  std::array<std::pair<int, Factor>, 6> f;
  std::vector<std::pair<int, double>> dw;
  for (const ShapeTarget& t : a.targets) {
    const int n = target_factors(t.factors, s, measures, f);
    const double w = product(f, n);
    dw.clear();
    for (int i = 0; i < n; ++i) {
      const double d = f[static_cast<std::size_t>(i)].second.derivative * product(f, n, i);
      if (d != 0.0) dw.emplace_back(f[static_cast<std::size_t>(i)].first, d);
    }
    if (w != 0.0) apply_target(v, a, t, w);
    if (dw.empty()) continue;
    const std::span<const int> vertices = a.vertices_of(t);
    const std::span<const float> deltas = a.deltas_of(t);
    for (std::size_t k = 0; k < vertices.size(); ++k) {
      for (int axis = 0; axis < 3; ++axis) {
        const double delta = deltas[3 * k + static_cast<std::size_t>(axis)];
        double* row = D.data() + (3 * static_cast<Eigen::Index>(vertices[k]) + axis) * P;
        for (const auto& [p, d] : dw) row[p] += delta * d;
      }
    }
  }
  ShapeLinearization out;
  out.parameters = shape_parameter_names(a);
  out.at = shape_parameter_vector(a, s);
  const MatrixX3dR joints_mh = joint_positions(a, v);
  const auto V = static_cast<Eigen::Index>(a.body_vertices.size());
  const auto J = static_cast<Eigen::Index>(a.joint_names.size());
  out.vertices.resize(V, 3);
  out.d_vertices.resize(3 * V, P);
  out.joints.resize(J, 3);
  out.d_joints.resize(3 * J, P);
  // OpenSim (x, y, z) = 0.1 (z_mh, y_mh, -x_mh).
  const auto to_osim = [&](Eigen::MatrixXd& dest, Eigen::Index row, const Eigen::RowVectorXd& dx,
                           const Eigen::RowVectorXd& dy, const Eigen::RowVectorXd& dz) {
    dest.row(3 * row) = 0.1 * dz;
    dest.row(3 * row + 1) = 0.1 * dy;
    dest.row(3 * row + 2) = -0.1 * dx;
  };
  for (Eigen::Index i = 0; i < V; ++i) {
    const Eigen::Index b = a.body_vertices[static_cast<std::size_t>(i)];
    out.vertices.row(i) = makehuman_to_opensim(v.row(b).transpose()).transpose();
    to_osim(out.d_vertices, i, D.row(3 * b), D.row(3 * b + 1), D.row(3 * b + 2));
  }
  for (Eigen::Index j = 0; j < J; ++j) {
    out.joints.row(j) = makehuman_to_opensim(joints_mh.row(j).transpose()).transpose();
    Eigen::RowVectorXd dx = Eigen::RowVectorXd::Zero(P), dy = dx, dz = dx;
    const int begin = a.joint_offsets[static_cast<std::size_t>(j)],
              end = a.joint_offsets[static_cast<std::size_t>(j) + 1];
    for (int k = begin; k < end; ++k) {
      const Eigen::Index b = a.joint_vertices[static_cast<std::size_t>(k)];
      dx += D.row(3 * b);
      dy += D.row(3 * b + 1);
      dz += D.row(3 * b + 2);
    }
    const double inv = 1.0 / static_cast<double>(end - begin);
    to_osim(out.d_joints, j, dx * inv, dy * inv, dz * inv);
  }
  return out;
}

namespace {
MatrixX3dR predict(const MatrixX3dR& x0, const Eigen::MatrixXd& d, const Eigen::VectorXd& at,
                   const Eigen::VectorXd& p) {
  if (p.size() != at.size()) {
    throw std::invalid_argument(fmt::format("shape parameter vector has {} entries, expected {}", p.size(), at.size()));
  }
  const Eigen::VectorXd step = d * (p - at);
  MatrixX3dR out = x0;
  out += Eigen::Map<const MatrixX3dR>(step.data(), x0.rows(), 3);
  return out;
}
}  // namespace

MatrixX3dR predict_vertices(const ShapeLinearization& lin, const Eigen::VectorXd& p) {
  return predict(lin.vertices, lin.d_vertices, lin.at, p);
}

MatrixX3dR predict_joints(const ShapeLinearization& lin, const Eigen::VectorXd& p) {
  return predict(lin.joints, lin.d_joints, lin.at, p);
}

}  // namespace osimskin::body
