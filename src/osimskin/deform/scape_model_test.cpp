// The learned SCAPE pose model: a reader for BASH's binary layout (fed files that this test writes
// byte by byte from scape-model-format.md), eq. 3's regression and twists, and the ScapeDeformer
// on a two-part bent cylinder with a synthetic model, plus the blended-rotation source.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/deform/body_regions.hpp"
#include "osimskin/deform/bone_transforms.hpp"
#include "osimskin/deform/linear_blend_skinning.hpp"
#include "osimskin/deform/scape_deformer.hpp"
#include "osimskin/deform/scape_model.hpp"
#include "osimskin/deform/sole_height.hpp"
#include "osimskin/geometry/mesh_volume.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "support/input_error.hpp"
#include "support/synthetic_body.hpp"
#include "support/test_data.hpp"

namespace osimskin::deform {
namespace {

constexpr double kPi = std::numbers::pi;

// Little-endian bytes, as MSVC x64 writes them.
struct Bytes {
  std::string s;
  void i32(int v) { u32(static_cast<std::uint32_t>(v)); }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
  void f64(double d) {
    std::uint64_t v;
    std::memcpy(&v, &d, 8);
    for (int i = 0; i < 8; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
  }
};

// What the test puts into a model file.
struct ModelSpec {
  MatrixX3dR vertices;
  MatrixX3iR triangles;
  std::vector<std::vector<int>> part_vertices;
  std::vector<int> triangle_part;
  std::vector<std::array<int, 2>> triangle_joints;
  std::vector<double> regression;  // 63 per triangle
  std::vector<Eigen::Matrix3d> bases;
  struct J {
    int part0, part1;
    Eigen::Vector3d pos, rot;
  };
  std::vector<J> joints;
  bool tail = true;
};

std::string write_model(const ModelSpec& m) {
  Bytes b;
  b.s = "scape model container   ";
  b.i32(static_cast<int>(m.vertices.rows()));
  for (Eigen::Index v = 0; v < m.vertices.rows(); ++v)
    for (int c = 0; c < 3; ++c) b.f64(m.vertices(v, c));
  const int nt = static_cast<int>(m.triangles.rows());
  b.i32(nt);
  for (int f = 0; f < nt; ++f)
    for (int c = 0; c < 3; ++c) b.i32(m.triangles(f, c));
  b.i32(static_cast<int>(m.part_vertices.size()));
  for (std::size_t p = 0; p < m.part_vertices.size(); ++p) {
    b.i32(static_cast<int>(p) + 100);  // part IDs are stored, not used
    b.i32(static_cast<int>(m.part_vertices[p].size()));
    for (int v : m.part_vertices[p]) b.u32(static_cast<std::uint32_t>(v));
    std::vector<int> tris;
    for (int f = 0; f < nt; ++f)
      if (m.triangle_part[static_cast<std::size_t>(f)] == static_cast<int>(p)) tris.push_back(f);
    b.i32(static_cast<int>(tris.size()));
    for (int f : tris) b.u32(static_cast<std::uint32_t>(f));
    for (double t : {0.1 * static_cast<double>(p), 0.2, 0.3}) b.f64(t);  // translation
    for (int i = 0; i < 9; ++i) b.f64(i % 4 == 0 ? 1.0 : 0.0);           // rotation, row-major
  }
  b.i32(nt);
  for (const auto& j : m.triangle_joints) {
    b.i32(j[0]);
    b.i32(j[1]);
  }
  b.i32(nt);
  for (double a : m.regression) b.f64(a);
  b.i32(static_cast<int>(m.bases.size()));
  for (const auto& basis : m.bases)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) b.f64(basis(r, c));
  b.i32(static_cast<int>(m.joints.size()));
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    b.i32(static_cast<int>(j) + 200);
    b.i32(m.joints[j].part0);
    b.i32(m.joints[j].part1);
    b.i32(0x7ead);  // padding
    for (int c = 0; c < 3; ++c) b.f64(m.joints[j].pos[c]);
    for (int c = 0; c < 3; ++c) b.f64(m.joints[j].rot[c]);
  }
  b.i32(nt);
  for (int p : m.triangle_part) b.i32(p);
  b.i32(9 * nt);  // mean deformation gradient: identity per triangle
  for (int f = 0; f < nt; ++f)
    for (int i = 0; i < 9; ++i) b.f64(i % 4 == 0 ? 1.0 : 0.0);
  b.i32(nt);  // neighbours (not used): -1
  for (int f = 0; f < 3 * nt; ++f) b.i32(-1);
  b.i32(2);  // shape PCA: 2 vectors of 5
  b.i32(5);
  b.f64(3.0);
  b.f64(1.5);
  for (int i = 0; i < 10; ++i) b.f64(0.01 * i);
  b.i32(nt);  // manifold triangles: all of them
  for (int f = 0; f < nt; ++f)
    for (int c = 0; c < 3; ++c) b.i32(m.triangles(f, c));
  if (m.tail) {
    b.i32(3);
    for (double a : {0.1, 0.2, 0.3}) b.f64(a);
    b.i32(1);  // pose PCA: 1 vector of 3
    b.i32(3);
    b.f64(7.0);
    for (double a : {1.0, 0.0, -1.0}) b.f64(a);
    b.i32(2);
    b.f64(-4.0);
    b.f64(4.0);
  }
  return b.s;
}

// A two-segment tube and the model over its own vertices: part 0 = the vertices bound only to
// segment 1, part 1 = only to segment 2 (so Kabsch finds the bone rotations exactly); one joint;
// every triangle driven by it. Q_f = (1 + k * (B^T r).x) I with B mapping the bend axis z onto x.
struct Cylinder {
  test::TubeChainSpec spec;
  fit::FittedBody body;
};
Cylinder cylinder() {
  Cylinder c;
  c.spec.ring_vertices = 24;
  c.spec.rings_per_segment = 12;
  c.body = test::tube_chain(c.spec);
  return c;
}

ModelSpec cylinder_model(const fit::FittedBody& body, double k) {
  ModelSpec m;
  m.vertices = body.rest_vertices;
  m.triangles = body.triangles;
  m.part_vertices.resize(2);
  for (Eigen::Index v = 0; v < body.rest_vertices.rows(); ++v)
    if (body.weight_values(v, 0) == 1.0f)
      m.part_vertices[static_cast<std::size_t>(body.weight_bodies(v, 0) - 1)].push_back(static_cast<int>(v));
  const std::vector<int> dominant = triangle_dominant_body(body);
  for (int b : dominant) m.triangle_part.push_back(b - 1);
  m.triangle_joints.assign(static_cast<std::size_t>(body.triangles.rows()), {0, -1});
  m.regression.assign(static_cast<std::size_t>(body.triangles.rows()) * 63, 0.0);
  for (std::size_t f = 0; f < static_cast<std::size_t>(body.triangles.rows()); ++f)
    for (int i = 0; i < 3; ++i) {
      double* a = m.regression.data() + f * 63 + static_cast<std::size_t>(i * 3 + i) * 7;
      a[6] = 1.0;
      a[0] = k;     // r0.x: after the basis, the bend about z
      a[2] = 0.25;  // r0.z: zero after the basis; would change the result if B were ignored
    }
  Eigen::Matrix3d basis;
  basis << 0, 1, 0, 0, 0, 1, 1, 0, 0;  // B^T r = (r.z, r.x, r.y)
  m.bases = {basis};
  m.joints = {{0, 1, Eigen::Vector3d(0.3, 0, 0), Eigen::Vector3d(0.01, 0.02, 0.03)}};
  return m;
}

// An InputError naming the fragment and, unless at_byte is false, the byte it is at.
void expect_input_error(const std::function<void()>& f, const std::string& fragment, bool at_byte = true) {
  const auto e = test::expect_input_error(f, fragment);
  if (e && at_byte) {
    EXPECT_NE(e->where().find("byte"), std::string::npos) << e->where();
  }
}

TEST(ScapeModel, ReadsBashsBinaryLayout) {
  const Cylinder c = cylinder();
  const ModelSpec spec = cylinder_model(c.body, 0.5);
  const auto dir = test::scratch_dir("deform-scape-model");
  const auto file = dir / "SCAPE_pose.bin";
  {
    std::ofstream out(file, std::ios::binary);
    const std::string bytes = write_model(spec);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  const ScapeModel m = read_scape_model(file);
  EXPECT_EQ(m.file, file);
  EXPECT_EQ(m.vertices, spec.vertices);
  EXPECT_EQ(m.triangles, spec.triangles);
  ASSERT_EQ(m.parts.size(), 2u);
  EXPECT_EQ(m.parts[1].id, 101);
  EXPECT_EQ(m.parts[0].vertices, spec.part_vertices[0]);
  EXPECT_EQ(m.parts[1].vertices, spec.part_vertices[1]);
  EXPECT_EQ(m.parts[1].transform.translation, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(m.parts[1].transform.rotation, Eigen::Matrix3d::Identity());
  std::size_t part_triangles = m.parts[0].triangles.size() + m.parts[1].triangles.size();
  EXPECT_EQ(part_triangles, static_cast<std::size_t>(spec.triangles.rows()));
  EXPECT_EQ(m.triangle_joints(5, 0), 0);
  EXPECT_EQ(m.triangle_joints(5, 1), -1);
  EXPECT_EQ(m.regression, spec.regression);
  ASSERT_EQ(m.joint_bases.size(), 1u);
  EXPECT_EQ(m.joint_bases[0], spec.bases[0]);
  ASSERT_EQ(m.joints.size(), 1u);
  EXPECT_EQ(m.joints[0].id, 200);
  EXPECT_EQ(m.joints[0].part1, 1);
  EXPECT_EQ(m.joints[0].position, Eigen::Vector3d(0.3, 0, 0));
  EXPECT_EQ(m.joints[0].rotation, Eigen::Vector3d(0.01, 0.02, 0.03));
  EXPECT_EQ(m.triangle_parts, spec.triangle_part);
  EXPECT_EQ(m.mean_gradient.size(), static_cast<std::size_t>(9 * spec.triangles.rows()));
  EXPECT_EQ(m.triangle_neighbours.rows(), spec.triangles.rows());
  EXPECT_EQ(m.shape_pca.eigenvalues, Eigen::Vector2d(3.0, 1.5));
  EXPECT_EQ(m.shape_pca.eigenvectors.rows(), 2);
  EXPECT_EQ(m.shape_pca.eigenvectors(1, 4), 0.09);
  EXPECT_EQ(m.manifold_triangles, spec.triangles);
  EXPECT_TRUE(m.has_pose_pca);
  EXPECT_EQ(m.mean_joint_angles, (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(m.pose_pca.eigenvectors(0, 2), -1.0);
  EXPECT_TRUE(m.has_mean_coefficients);
  EXPECT_EQ(m.mean_coefficients, (std::vector<double>{-4.0, 4.0}));

  ModelSpec short_spec = spec;
  short_spec.tail = false;
  const ScapeModel s = parse_scape_model(write_model(short_spec), "short.bin");
  EXPECT_FALSE(s.has_pose_pca);
  EXPECT_FALSE(s.has_mean_coefficients);
}

TEST(ScapeModel, RejectsBadFiles) {
  const Cylinder c = cylinder();
  const ModelSpec spec = cylinder_model(c.body, 0.0);
  const std::string good = write_model(spec);
  ASSERT_NO_THROW(parse_scape_model(good, "good.bin"));

  std::string bad = good;
  bad[0] = 'S';
  expect_input_error([&] { parse_scape_model(bad, "bad.bin"); }, "not a SCAPE model container");
  for (std::size_t cut : {10ul, 30ul, good.size() / 3, good.size() / 2, good.size() - 9})
    expect_input_error([&] { parse_scape_model(good.substr(0, cut), "cut.bin"); }, "truncated");
  expect_input_error([&] { parse_scape_model(good + "xyz", "long.bin"); }, "trailing bytes");

  const std::size_t nv = static_cast<std::size_t>(spec.vertices.rows());
  bad = good;
  const std::size_t first_triangle = 24 + 4 + 24 * nv + 4;
  bad[first_triangle] = static_cast<char>(0xff);  // vertex index 255 + ...: out of range
  bad[first_triangle + 1] = static_cast<char>(0xff);
  expect_input_error([&] { parse_scape_model(bad, "tri.bin"); }, "names vertex");

  ModelSpec wrong_joint = spec;
  wrong_joint.joints[0].part1 = 2;
  expect_input_error([&] { parse_scape_model(write_model(wrong_joint), "joint.bin"); }, "there are 2 parts");

  ModelSpec wrong_tri_joint = spec;
  wrong_tri_joint.triangle_joints[3] = {1, -1};
  expect_input_error([&] { parse_scape_model(write_model(wrong_tri_joint), "tj.bin"); }, "names joint 1");

  ModelSpec fewer = spec;
  fewer.regression.resize(fewer.regression.size() - 63);
  // The count written is still numT, so the regression block runs into the next items and the
  // file ends early.
  expect_input_error([&] { parse_scape_model(write_model(fewer), "fewer.bin"); }, "");

  EXPECT_THROW(read_scape_model(test::scratch_dir("deform-scape-missing") / "none.bin"), InputError);
}

TEST(ScapeModel, PoseDeformationFollowsTheRegressionLayout) {
  ScapeModel m;
  m.regression.resize(2 * 63);
  for (std::size_t i = 0; i < m.regression.size(); ++i) m.regression[i] = std::sin(1.3 * static_cast<double>(i));
  const Eigen::Vector3d r0(0.3, -0.2, 0.5), r1(-0.7, 0.1, 0.05);
  const Eigen::Matrix3d q = m.pose_deformation(1, r0, r1);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double* a = m.regression.data() + 63 + (i * 3 + j) * 7;
      const double expected =
          r0.dot(Eigen::Vector3d(a[0], a[1], a[2])) + r1.dot(Eigen::Vector3d(a[3], a[4], a[5])) + a[6];
      EXPECT_NEAR(q(i, j), expected, 1e-15);
    }
}

TEST(ScapeModel, JointTwistIsTheRotationVectorOfTheRelativeRotation) {
  const Eigen::Matrix3d rz = axis_angle_rotation(Eigen::Vector3d::UnitZ(), 0.8);
  // BASH: r = -getRotVec(R_part1^T R_part0) and getRotVec(R) = -rho(R): a child bent by +0.8 about
  // z relative to its parent has the twist rho(Rz(-0.8)) = (0, 0, -0.8).
  EXPECT_LT(
      (scape_joint_twist(Eigen::Matrix3d::Identity(), rz, Eigen::Matrix3d::Identity()) - Eigen::Vector3d(0, 0, -0.8))
          .norm(),
      1e-14);
  Eigen::Matrix3d basis;
  basis << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  EXPECT_LT((scape_joint_twist(Eigen::Matrix3d::Identity(), rz, basis) - Eigen::Vector3d(-0.8, 0, 0)).norm(), 1e-14);
  // Near pi and for a general axis.
  const Eigen::Vector3d axis = Eigen::Vector3d(1, -2, 0.5).normalized();
  for (double angle : {1e-9, 0.4, 3.1, 3.14159})
    EXPECT_LT((rotation_vector(axis_angle_rotation(axis, angle)) - angle * axis).norm(), 1e-9) << angle;
}

// Bends segment 2 of the cylinder by `angle` about z at the joint.
struct Frame {
  std::vector<RigidTransform> bones;
  MatrixX3dR lbs;
};
Frame bend(const Cylinder& c, double angle) {
  const std::vector<Eigen::Matrix3d> joints{Eigen::Matrix3d::Identity(),
                                            axis_angle_rotation(Eigen::Vector3d::UnitZ(), angle)};
  Frame f;
  f.bones.resize(3);
  bone_transforms(test::tube_chain_ground_transforms(c.spec, joints), inverse_bind(c.body.bind), f.bones);
  f.lbs.resize(c.body.rest_vertices.rows(), 3);
  linear_blend_skinning(c.body, f.bones, f.lbs);
  return f;
}

TEST(ScapeDeformer, LearnedModelDrivesTheSolve) {
  const Cylinder c = cylinder();
  const ScapeModel rigid = parse_scape_model(write_model(cylinder_model(c.body, 0.0)), "k0.bin");
  const double k = 0.4;
  const ScapeModel scaling = parse_scape_model(write_model(cylinder_model(c.body, k)), "k.bin");
  ScapeDeformer d0(c.body, &rigid), dk(c.body, &scaling);
  EXPECT_EQ(d0.source(), GradientSource::learned);
  EXPECT_STREQ(dk.source_name(), "learned SCAPE model");

  // At rest every twist is zero, Q_f = I, and the skin is the rest skin.
  const Frame rest = bend(c, 0.0);
  MatrixX3dR out(c.body.rest_vertices.rows(), 3);
  dk.deform(rest.lbs, rest.bones, out);
  EXPECT_LT((out - c.body.rest_vertices).cwiseAbs().maxCoeff(), 1e-9);

  // Bent by theta: twist (B^T r).x = r.z = -theta, so Q_f = (1 - k theta) I on every triangle, and
  // eq. 4 scales the k = 0 solution by exactly that (volume by its cube).
  const double theta = 1.0;
  const Frame bent = bend(c, theta);
  MatrixX3dR out0(out.rows(), 3), outk(out.rows(), 3);
  d0.deform(bent.lbs, bent.bones, out0);
  dk.deform(bent.lbs, bent.bones, outk);
  const double s = 1.0 - k * theta;
  EXPECT_NEAR(geometry::signed_volume(outk, c.body.triangles) / geometry::signed_volume(out0, c.body.triangles),
              s * s * s, 1e-9);
  for (const auto& g : dk.gradients()) ASSERT_NEAR(g.determinant(), s * s * s, 1e-9);
  // With Q = I, each triangle follows its part's rotation: the far ends sit where the skin put them.
  double worst_end = 0.0;
  for (Eigen::Index v = 0; v < out0.rows(); ++v)
    if (std::abs(c.body.rest_vertices(v, 0) - 0.3) > 0.2)
      worst_end = std::max(worst_end, (out0.row(v) - bent.lbs.row(v)).norm());
  EXPECT_LT(worst_end, 0.01);

  // A body that is not the model's topology is refused.
  test::TubeChainSpec other = c.spec;
  other.ring_vertices = 20;
  expect_input_error([&] { ScapeDeformer bad(test::tube_chain(other), &rigid); }, "template vertices", false);
}

TEST(ScapeDeformer, BlendedRotationsAreExactForRigidMotion) {
  const Cylinder c = cylinder();
  ScapeDeformer d(c.body);
  EXPECT_EQ(d.source(), GradientSource::blended);
  EXPECT_STREQ(d.source_name(), "blended rotations");
  RigidTransform x;
  x.rotation = axis_angle_rotation(Eigen::Vector3d(0.2, 1, 0.3).normalized(), 0.9);
  x.translation = {0.4, 1.0, -0.2};
  const std::vector<RigidTransform> bones(3, x);
  MatrixX3dR lbs(c.body.rest_vertices.rows(), 3), out(lbs.rows(), 3);
  linear_blend_skinning(c.body, bones, lbs);
  d.deform(lbs, bones, out);
  EXPECT_LT((out - lbs).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((d.registration().rotation - Eigen::Matrix3d::Identity()).norm(), 1e-9);
}

// Bends segment 2 of a two-segment tube with weight blend zones of `blend` segment lengths.
Frame bend_tube(const test::TubeChainSpec& spec, const fit::FittedBody& body, double angle) {
  Cylinder c{spec, body};
  return bend(c, angle);
}

TEST(ScapeDeformer, BlendedRotationsJoinThePartsWithoutFolding) {
  // A 90-degree elbow with a narrow blend zone: linear blend skinning folds the inner side into
  // itself; the blended-rotation solve does not.
  test::TubeChainSpec spec;
  spec.ring_vertices = 24;
  spec.rings_per_segment = 24;
  spec.blend = 0.3;
  const fit::FittedBody body = test::tube_chain(spec);
  const Frame f = bend_tube(spec, body, kPi / 2);
  ASSERT_GT(geometry::count_self_intersections(f.lbs, body.triangles), 10u);
  for (PartRotationSource rotations : {PartRotationSource::bone_transforms, PartRotationSource::kabsch}) {
    ScapeDeformerOptions options;
    options.blended_rotations = rotations;
    ScapeDeformer d(body, nullptr, options);
    MatrixX3dR out(f.lbs.rows(), 3);
    d.deform(f.lbs, f.bones, out);
    EXPECT_EQ(geometry::count_self_intersections(out, body.triangles), 0u);
    // Away from the elbow, each part is its rigidly carried rest shape.
    double far = 0.0;
    for (Eigen::Index v = 0; v < out.rows(); ++v)
      if (std::abs(body.rest_vertices(v, 0) - 0.3) > 0.2) far = std::max(far, (out.row(v) - f.lbs.row(v)).norm());
    EXPECT_LT(far, 0.02);
  }
}

TEST(ScapeDeformer, BlendedRotationsKeepVolumeBetterThanLbsWithWideBlends) {
  test::TubeChainSpec spec;
  spec.ring_vertices = 24;
  spec.rings_per_segment = 24;
  spec.blend = 1.0;
  const fit::FittedBody body = test::tube_chain(spec);
  const double rest = geometry::signed_volume(body.rest_vertices, body.triangles);
  const Frame f = bend_tube(spec, body, kPi / 2);
  ScapeDeformer d(body);
  MatrixX3dR out(f.lbs.rows(), 3);
  d.deform(f.lbs, f.bones, out);
  const double lbs_loss = 1.0 - geometry::signed_volume(f.lbs, body.triangles) / rest;
  const double scape_loss = 1.0 - geometry::signed_volume(out, body.triangles) / rest;
  EXPECT_GT(lbs_loss, 0.03);
  EXPECT_LT(std::abs(scape_loss), 0.7 * lbs_loss);
}

// An arm (torso, humerus, ulna, hand; the elbow bent 100 degrees, the shoulder 40) held at the
// torso as the pelvis is: with the hand free the solve carries the forearm off its skinned place
// (on the Hamner run the ulna's bone ended outside the skin); held, the hand stays where skinning
// put it and the forearm with it.
TEST(ScapeDeformer, HandWeightsKeepTheForearmOnItsBones) {
  test::TubeChainSpec spec;
  spec.segments = 4;
  spec.ring_vertices = 24;
  spec.rings_per_segment = 12;
  spec.blend = 0.5;
  spec.body_names = {"ground", "torso", "humerus_r", "ulna_r", "hand_r"};
  const fit::FittedBody body = test::tube_chain(spec);
  const std::vector<Eigen::Matrix3d> joints{
      Eigen::Matrix3d::Identity(), axis_angle_rotation(Eigen::Vector3d::UnitY(), 0.7),
      axis_angle_rotation(Eigen::Vector3d::UnitZ(), 1.75), Eigen::Matrix3d::Identity()};
  std::vector<RigidTransform> bones(5);
  bone_transforms(test::tube_chain_ground_transforms(spec, joints), inverse_bind(body.bind), bones);
  MatrixX3dR lbs(body.rest_vertices.rows(), 3);
  linear_blend_skinning(body, bones, lbs);
  ScapeDeformerOptions free_hand;
  free_hand.root_body = 1;
  free_hand.hand_position_weight = 0.0;
  ScapeDeformerOptions held_hand = free_hand;
  held_hand.hand_position_weight = 10.0;
  EXPECT_EQ(ScapeDeformerOptions{}.hand_position_weight, 10.0) << "held by default";
  MatrixX3dR a(lbs.rows(), 3), b(lbs.rows(), 3);
  ScapeDeformer(body, nullptr, free_hand).deform(lbs, bones, a);
  ScapeDeformer(body, nullptr, held_hand).deform(lbs, bones, b);
  auto shift = [&](const MatrixX3dR& out, int part) {
    double sum = 0.0;
    int n = 0;
    for (Eigen::Index v = 0; v < out.rows(); ++v) {
      if (body.weight_bodies(v, 0) == part && body.weight_values(v, 0) == 1.0f) {
        sum += (out.row(v) - lbs.row(v)).norm();
        ++n;
      }
    }
    return sum / n;
  };
  EXPECT_LT(shift(b, 4), 0.25 * shift(a, 4)) << "the hand";
  EXPECT_LT(shift(b, 3), shift(a, 3)) << "the forearm";
  EXPECT_LT(shift(b, 4), 0.002);
}

TEST(ScapeDeformer, FootWeightsKeepTheFootWhereSkinningPutIt) {
  // A leg: femur, tibia, foot, the knee bent 90 degrees. The solve moves the parts relative to
  // each other; the registration decides which part stays where skinning put it.
  test::TubeChainSpec spec;
  spec.segments = 3;
  spec.ring_vertices = 24;
  spec.rings_per_segment = 12;
  spec.blend = 0.5;
  spec.body_names = {"ground", "femur_r", "tibia_r", "calcn_r"};
  const fit::FittedBody body = test::tube_chain(spec);
  const std::vector<Eigen::Matrix3d> joints{
      Eigen::Matrix3d::Identity(), axis_angle_rotation(Eigen::Vector3d::UnitZ(), kPi / 2), Eigen::Matrix3d::Identity()};
  std::vector<RigidTransform> bones(4);
  bone_transforms(test::tube_chain_ground_transforms(spec, joints), inverse_bind(body.bind), bones);
  MatrixX3dR lbs(body.rest_vertices.rows(), 3);
  linear_blend_skinning(body, bones, lbs);

  ScapeDeformerOptions registered;  // BASH's placement, the registration weighted to the feet
  registered.foot_position_weight = 0.0;
  ScapeDeformer weighted(body, nullptr, registered);
  ScapeDeformerOptions flat = registered;
  flat.registration_body_weights = {1.0, 1.0, 1.0, 1.0};
  ScapeDeformer unweighted(body, nullptr, flat);
  ScapeDeformer held(body);  // the default: the feet held in the solve itself
  MatrixX3dR a(lbs.rows(), 3), b(lbs.rows(), 3), c(lbs.rows(), 3);
  weighted.deform(lbs, bones, a);
  unweighted.deform(lbs, bones, b);
  held.deform(lbs, bones, c);
  auto foot_shift = [&](const MatrixX3dR& out) {
    double sum = 0.0;
    int n = 0;
    for (Eigen::Index v = 0; v < out.rows(); ++v)
      if (body.weight_bodies(v, 0) == 3 && body.weight_values(v, 0) == 1.0f) {
        sum += (out.row(v) - lbs.row(v)).norm();
        ++n;
      }
    return sum / n;
  };
  EXPECT_GT(foot_shift(b), 0.003) << "unweighted, the foot drifts";
  EXPECT_LT(foot_shift(a), 0.25 * foot_shift(b));
  const SoleReference soles = sole_reference(body, 0.005);
  EXPECT_LT(std::abs(sole_height_error(soles, a, lbs).mean_difference),
            std::abs(sole_height_error(soles, b, lbs).mean_difference));
  // Held in the solve, the foot stays closer still: under 1 mm on average here.
  EXPECT_LT(foot_shift(c), foot_shift(a));
  EXPECT_LT(foot_shift(c), 0.001);
  EXPECT_LE(sole_height_error(soles, c, lbs).max_abs_difference, sole_height_error(soles, a, lbs).max_abs_difference);

  // Both factorisations give the same skin.
  ScapeDeformerOptions umf;
  umf.solver = SparseSolver::umfpack;
  ScapeDeformer u(body, nullptr, umf);
  MatrixX3dR cu(lbs.rows(), 3);
  u.deform(lbs, bones, cu);
  EXPECT_LT((cu - c).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(u.solver().solver(), SparseSolver::umfpack);
  EXPECT_THROW(u.deform(lbs, std::vector<RigidTransform>(2), cu), std::invalid_argument);
  EXPECT_THROW(u.deform(lbs, bones, lbs), std::invalid_argument);
}

}  // namespace
}  // namespace osimskin::deform
