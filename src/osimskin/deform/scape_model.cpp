#include "osimskin/deform/scape_model.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "osimskin/core/error.hpp"
#include "osimskin/io/mesh.hpp"

namespace osimskin::deform {

namespace {

constexpr std::string_view kHeader = "scape model container   ";

// Little-endian reader over the file's bytes; every read checks what is left.
class Reader {
 public:
  Reader(std::string_view bytes, const std::filesystem::path& file) : bytes_(bytes), file_(file) {}

  std::size_t offset() const { return pos_; }
  std::size_t left() const { return bytes_.size() - pos_; }

  [[noreturn]] void fail(std::size_t at, const std::string& message) const {
    throw_input(file_, fmt::format("byte {}", at), "{}", message);
  }

  void need(std::size_t count, std::size_t size, const char* what) const {
    if (size != 0 && count > left() / size)
      fail(pos_, fmt::format("{}: {} x {} bytes expected, {} left (truncated file?)", what, count, size, left()));
  }

  std::uint32_t u32(const char* what) {
    need(1, 4, what);
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes_[pos_ + static_cast<std::size_t>(i)]);
    pos_ += 4;
    return v;
  }
  int i32(const char* what) { return static_cast<int>(u32(what)); }
  double f64(const char* what) {
    need(1, 8, what);
    std::uint64_t v = 0;
    for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(bytes_[pos_ + static_cast<std::size_t>(i)]);
    pos_ += 8;
    return std::bit_cast<double>(v);
  }
  // A count: non-negative, and that many elements of `size` bytes must fit in what is left.
  std::size_t count(const char* what, std::size_t size) {
    const std::size_t at = pos_;
    const int n = i32(what);
    if (n < 0) fail(at, fmt::format("{}: negative count {}", what, n));
    need(static_cast<std::size_t>(n), size, what);
    return static_cast<std::size_t>(n);
  }
  void skip(std::size_t n, const char* what) {
    need(n, 1, what);
    pos_ += n;
  }
  std::string_view take(std::size_t n, const char* what) {
    need(n, 1, what);
    const auto s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }

 private:
  std::string_view bytes_;
  const std::filesystem::path& file_;
  std::size_t pos_ = 0;
};

void read_pca(Reader& in, ScapePca& pca, const char* what) {
  const std::size_t n = in.count(what, 8);
  const int size = in.i32(what);
  if (size < 0) in.fail(in.offset() - 4, fmt::format("{}: negative vector size {}", what, size));
  pca.eigenvalues.resize(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) pca.eigenvalues[static_cast<Eigen::Index>(i)] = in.f64(what);
  in.need(n, static_cast<std::size_t>(size) * 8, what);
  pca.eigenvectors.resize(static_cast<Eigen::Index>(n), size);
  for (std::size_t i = 0; i < n; ++i)
    for (int j = 0; j < size; ++j) pca.eigenvectors(static_cast<Eigen::Index>(i), j) = in.f64(what);
}

void read_triangles(Reader& in, MatrixX3iR& out, std::size_t n, int vertex_count, const char* what) {
  out.resize(static_cast<Eigen::Index>(n), 3);
  for (std::size_t f = 0; f < n; ++f)
    for (int c = 0; c < 3; ++c) {
      const std::size_t at = in.offset();
      const int v = in.i32(what);
      if (v < 0 || v >= vertex_count)
        in.fail(at,
                fmt::format("{}: triangle {} names vertex {}, but there are {} vertices", what, f, v, vertex_count));
      out(static_cast<Eigen::Index>(f), c) = v;
    }
}

std::size_t check_same_count(Reader& in, std::size_t numT, const char* what) {
  const std::size_t at = in.offset();
  const int n = in.i32(what);
  if (n < 0 || static_cast<std::size_t>(n) != numT)
    in.fail(at, fmt::format("{}: count {} but the template has {} triangles", what, n, numT));
  return numT;
}

}  // namespace

ScapeModel parse_scape_model(std::string_view bytes, const std::filesystem::path& name_for_errors) {
  Reader in(bytes, name_for_errors);
  ScapeModel m;
  m.file = name_for_errors;

  // 1. header
  if (in.take(kHeader.size(), "header") != kHeader)
    in.fail(0, fmt::format("not a SCAPE model container: the file must start with \"{}\"", kHeader));

  // 2. template vertices
  const std::size_t numV = in.count("template vertices", 24);
  if (numV == 0) in.fail(in.offset() - 4, "template vertices: none");
  m.vertices.resize(static_cast<Eigen::Index>(numV), 3);
  for (std::size_t v = 0; v < numV; ++v)
    for (int c = 0; c < 3; ++c) m.vertices(static_cast<Eigen::Index>(v), c) = in.f64("template vertices");
  const int nv = static_cast<int>(numV);

  // 3. triangles
  const std::size_t numT = in.count("template triangles", 12);
  if (numT == 0) in.fail(in.offset() - 4, "template triangles: none");
  read_triangles(in, m.triangles, numT, nv, "template triangles");

  // 4. parts
  const std::size_t numP = in.count("parts", 4 + 4 + 4 + 96);
  if (numP == 0) in.fail(in.offset() - 4, "parts: none");
  m.parts.resize(numP);
  for (std::size_t p = 0; p < numP; ++p) {
    ScapePart& part = m.parts[p];
    part.id = in.i32("part id");
    const std::size_t pv = in.count("part vertices", 4);
    part.vertices.resize(pv);
    for (std::size_t i = 0; i < pv; ++i) {
      const std::size_t at = in.offset();
      const std::uint32_t v = in.u32("part vertices");
      if (v >= numV) in.fail(at, fmt::format("part {} names vertex {}, but there are {} vertices", p, v, numV));
      part.vertices[i] = static_cast<int>(v);
    }
    const std::size_t pt = in.count("part triangles", 4);
    part.triangles.resize(pt);
    for (std::size_t i = 0; i < pt; ++i) {
      const std::size_t at = in.offset();
      const std::uint32_t t = in.u32("part triangles");
      if (t >= numT) in.fail(at, fmt::format("part {} names triangle {}, but there are {} triangles", p, t, numT));
      part.triangles[i] = static_cast<int>(t);
    }
    for (int c = 0; c < 3; ++c) part.transform.translation[c] = in.f64("part transform");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) part.transform.rotation(r, c) = in.f64("part transform");
  }

  // 5. triangle -> joints (checked against numJ below)
  check_same_count(in, numT, "triangle joints");
  in.need(numT, 8, "triangle joints");
  const std::size_t joints_at = in.offset();
  m.triangle_joints.resize(static_cast<Eigen::Index>(numT), 2);
  for (std::size_t f = 0; f < numT; ++f)
    for (int c = 0; c < 2; ++c) m.triangle_joints(static_cast<Eigen::Index>(f), c) = in.i32("triangle joints");

  // 6. regression
  check_same_count(in, numT, "pose regression");
  in.need(numT, 63 * 8, "pose regression");
  m.regression.resize(numT * 63);
  for (double& a : m.regression) a = in.f64("pose regression");

  // 7. joint PCA bases
  const std::size_t numJ = in.count("joint PCA bases", 72);
  m.joint_bases.resize(numJ);
  for (auto& b : m.joint_bases)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) b(r, c) = in.f64("joint PCA bases");

  // 8. joints
  {
    const std::size_t at = in.offset();
    const std::size_t n = in.count("joints", 64);
    if (n != numJ) in.fail(at, fmt::format("joints: {} joints but {} joint PCA bases", n, numJ));
  }
  m.joints.resize(numJ);
  for (std::size_t j = 0; j < numJ; ++j) {
    ScapeJoint& joint = m.joints[j];
    const std::size_t at = in.offset();
    joint.id = in.i32("joints");
    joint.part0 = in.i32("joints");
    joint.part1 = in.i32("joints");
    in.skip(4, "joints");  // MSVC padding before the doubles
    for (int c = 0; c < 3; ++c) joint.position[c] = in.f64("joints");
    for (int c = 0; c < 3; ++c) joint.rotation[c] = in.f64("joints");
    for (int p : {joint.part0, joint.part1})
      if (p < 0 || static_cast<std::size_t>(p) >= numP)
        in.fail(at, fmt::format("joint {} joins part {}, but there are {} parts", j, p, numP));
  }
  for (std::size_t f = 0; f < numT; ++f)
    for (int c = 0; c < 2; ++c) {
      const int j = m.triangle_joints(static_cast<Eigen::Index>(f), c);
      if (j < -1 || j >= static_cast<int>(numJ))
        in.fail(joints_at + (2 * f + static_cast<std::size_t>(c)) * 4,
                fmt::format("triangle joints: triangle {} names joint {}, but there are {} joints", f, j, numJ));
    }

  // 9. triangle -> part
  check_same_count(in, numT, "triangle parts");
  m.triangle_parts.resize(numT);
  for (std::size_t f = 0; f < numT; ++f) {
    const std::size_t at = in.offset();
    const int p = in.i32("triangle parts");
    if (p < 0 || static_cast<std::size_t>(p) >= numP)
      in.fail(at, fmt::format("triangle parts: triangle {} is in part {}, but there are {} parts", f, p, numP));
    m.triangle_parts[f] = p;
  }

  // 10. mean deformation gradient
  {
    const std::size_t n = in.count("mean deformation gradient", 8);
    m.mean_gradient.resize(n);
    for (double& g : m.mean_gradient) g = in.f64("mean deformation gradient");
  }

  // 11. triangle neighbours
  {
    const std::size_t n = in.count("triangle neighbours", 12);
    m.triangle_neighbours.resize(static_cast<Eigen::Index>(n), 3);
    for (std::size_t f = 0; f < n; ++f)
      for (int c = 0; c < 3; ++c) {
        const std::size_t at = in.offset();
        const int t = in.i32("triangle neighbours");
        if (t < -1 || t >= static_cast<int>(numT))
          in.fail(at, fmt::format("triangle neighbours: neighbour {} of triangle {} is out of range", t, f));
        m.triangle_neighbours(static_cast<Eigen::Index>(f), c) = t;
      }
  }

  // 12. shape PCA
  read_pca(in, m.shape_pca, "shape PCA");

  // 13. manifold triangles
  read_triangles(in, m.manifold_triangles, in.count("manifold triangles", 12), nv, "manifold triangles");

  // 14. optional: mean joint angles + pose PCA, then mean SCAPE coefficients
  if (in.left() > 0) {
    const std::size_t n = in.count("mean joint angles", 8);
    m.mean_joint_angles.resize(n);
    for (double& a : m.mean_joint_angles) a = in.f64("mean joint angles");
    read_pca(in, m.pose_pca, "pose PCA");
    m.has_pose_pca = true;
  }
  if (in.left() > 0) {
    const std::size_t n = in.count("mean SCAPE coefficients", 8);
    m.mean_coefficients.resize(n);
    for (double& a : m.mean_coefficients) a = in.f64("mean SCAPE coefficients");
    m.has_mean_coefficients = true;
  }
  if (in.left() > 0) in.fail(in.offset(), fmt::format("{} trailing bytes after the last item", in.left()));
  return m;
}

ScapeModel read_scape_model(const std::filesystem::path& file) {
  const std::string bytes = io::read_file_bytes(file);
  return parse_scape_model(bytes, file);
}

Eigen::Matrix3d ScapeModel::pose_deformation(Eigen::Index f, const Eigen::Vector3d& r0,
                                             const Eigen::Vector3d& r1) const {
  const double* a = regression.data() + static_cast<std::size_t>(f) * 63;
  Eigen::Matrix3d q;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j, a += 7)
      q(i, j) = r0.x() * a[0] + r0.y() * a[1] + r0.z() * a[2] + r1.x() * a[3] + r1.y() * a[4] + r1.z() * a[5] + a[6];
  return q;
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(Eigen::Quaterniond(r).normalized());
  double angle = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (angle > std::numbers::pi) {  // fold onto [0, pi] (Eigen already does; kept for safety)
    angle = 2.0 * std::numbers::pi - angle;
    axis = -axis;
  }
  return angle * axis;
}

Eigen::Vector3d scape_joint_twist(const Eigen::Matrix3d& r_part0, const Eigen::Matrix3d& r_part1,
                                  const Eigen::Matrix3d& basis) {
  return basis.transpose() * rotation_vector(r_part1.transpose() * r_part0);
}

void scape_joint_twists(const ScapeModel& model, std::span<const Eigen::Matrix3d> part_rotations,
                        std::span<Eigen::Vector3d> out) {
  if (part_rotations.size() != model.parts.size() || out.size() != model.joints.size())
    throw std::invalid_argument(
        fmt::format("scape_joint_twists: {} part rotations for {} parts, {} outputs for {} joints",
                    part_rotations.size(), model.parts.size(), out.size(), model.joints.size()));
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    const ScapeJoint& joint = model.joints[j];
    out[j] = scape_joint_twist(part_rotations[static_cast<std::size_t>(joint.part0)],
                               part_rotations[static_cast<std::size_t>(joint.part1)], model.joint_bases[j]);
  }
}

void scape_pose_deformations(const ScapeModel& model, std::span<const Eigen::Vector3d> twists,
                             std::span<Eigen::Matrix3d> out) {
  if (twists.size() != model.joints.size() || out.size() != static_cast<std::size_t>(model.triangle_count()))
    throw std::invalid_argument(
        fmt::format("scape_pose_deformations: {} twists for {} joints, {} outputs for {} triangles", twists.size(),
                    model.joints.size(), out.size(), model.triangle_count()));
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  for (Eigen::Index f = 0; f < model.triangle_count(); ++f) {
    const int j0 = model.triangle_joints(f, 0), j1 = model.triangle_joints(f, 1);
    out[static_cast<std::size_t>(f)] = model.pose_deformation(f, j0 >= 0 ? twists[static_cast<std::size_t>(j0)] : zero,
                                                              j1 >= 0 ? twists[static_cast<std::size_t>(j1)] : zero);
  }
}

}  // namespace osimskin::deform
