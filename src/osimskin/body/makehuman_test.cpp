// Tests for the MakeHuman hm08 template (body/makehuman.hpp), on the shared CC0 assets and on
// copies made here. The template helpers (body/template.hpp): template_test.cpp.
#include "osimskin/body/makehuman.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <set>
#include <string>

#include "osimskin/body/template.hpp"
#include "osimskin/core/error.hpp"
#include "support/input_error.hpp"
#include "support/test_data.hpp"

namespace osimskin::body {
namespace {

namespace fs = std::filesystem;

fs::path data_dir() { return test::data("makehuman/makehuman/data"); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The text assets, read once for the whole suite.
const MakeHumanAssets& assets() {
  static const MakeHumanAssets a = [] {
    const auto t0 = std::chrono::steady_clock::now();
    MakeHumanAssets x = load_makehuman_assets(data_dir());
    std::cout << "[ info     ] MakeHuman text assets read in " << seconds_since(t0) * 1000 << " ms\n";
    return x;
  }();
  return a;
}

using test::expect_input_error;

double height_of(const BodyTemplate& t) { return bounds(t).sizes().y(); }

Eigen::Vector3d joint(const BodyTemplate& t, const std::string& name) {
  const auto p = joint_position(t, name);
  EXPECT_TRUE(p.has_value()) << name;
  return p.value_or(Eigen::Vector3d::Zero());
}

int target_index(const MakeHumanAssets& a, const std::string& name) {
  for (std::size_t i = 0; i < a.targets.size(); ++i) {
    if (a.targets[i].name == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no target " << name;
  return 0;
}

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

template <typename M>
bool same_matrix(const M& a, const M& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(a(0, 0))) == 0);
}

// Every field, bit for bit.
void expect_identical(const MakeHumanAssets& a, const MakeHumanAssets& b) {
  EXPECT_TRUE(same_matrix(a.base_vertices, b.base_vertices));
  EXPECT_TRUE(same_bytes(a.body_vertices, b.body_vertices));
  EXPECT_TRUE(same_matrix(a.body_triangles, b.body_triangles));
  EXPECT_EQ(a.joint_names, b.joint_names);
  EXPECT_TRUE(same_bytes(a.joint_offsets, b.joint_offsets));
  EXPECT_TRUE(same_bytes(a.joint_vertices, b.joint_vertices));
  ASSERT_EQ(a.bones.size(), b.bones.size());
  for (std::size_t i = 0; i < a.bones.size(); ++i) {
    EXPECT_EQ(a.bones[i].name, b.bones[i].name);
    EXPECT_EQ(a.bones[i].parent, b.bones[i].parent);
    EXPECT_EQ(a.bones[i].head_joint, b.bones[i].head_joint);
    EXPECT_EQ(a.bones[i].tail_joint, b.bones[i].tail_joint);
    EXPECT_EQ(a.bones[i].plane_joints, b.bones[i].plane_joints);
  }
  EXPECT_TRUE(same_bytes(a.weights.offsets, b.weights.offsets));
  EXPECT_TRUE(same_bytes(a.weights.bones, b.weights.bones));
  EXPECT_TRUE(same_bytes(a.weights.weights, b.weights.weights));
  EXPECT_EQ(a.measure_names, b.measure_names);
  EXPECT_TRUE(same_bytes(a.target_vertices, b.target_vertices));
  EXPECT_TRUE(same_bytes(a.target_deltas, b.target_deltas));
  ASSERT_EQ(a.targets.size(), b.targets.size());
  for (std::size_t i = 0; i < a.targets.size(); ++i) {
    EXPECT_EQ(a.targets[i].name, b.targets[i].name);
    EXPECT_EQ(a.targets[i].first, b.targets[i].first) << a.targets[i].name;
    EXPECT_EQ(a.targets[i].count, b.targets[i].count) << a.targets[i].name;
    EXPECT_EQ(a.targets[i].factors.kind, b.targets[i].factors.kind);
    EXPECT_EQ(a.targets[i].factors.gender, b.targets[i].factors.gender);
    EXPECT_EQ(a.targets[i].factors.measure, b.targets[i].factors.measure);
    EXPECT_EQ(a.targets[i].factors.direction, b.targets[i].factors.direction);
  }
}

// A copy of the data folder made of symbolic links (nothing is copied), with the files in
// `copied` as real copies that a test may change and the files in `left_out` absent.
fs::path linked_data_dir(const std::string& name, const std::set<std::string>& copied,
                         const std::set<std::string>& left_out = {}) {
  const fs::path out = test::scratch_dir(name) / "data";
  const fs::path src = data_dir();
  for (auto it = fs::recursive_directory_iterator(src); it != fs::recursive_directory_iterator(); ++it) {
    const std::string rel = fs::relative(it->path(), src).generic_string();
    if (it->is_directory()) {
      fs::create_directories(out / rel);
    } else if (left_out.count(rel)) {
      continue;
    } else if (copied.count(rel)) {
      fs::copy_file(it->path(), out / rel);
      fs::permissions(out / rel, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::add);
    } else {
      fs::create_symlink(it->path(), out / rel);
    }
  }
  return out;
}

// ---- Assets -----------------------------------------------------------------------------------

TEST(MakeHuman, AssetCounts) {
  const MakeHumanAssets& a = assets();
  EXPECT_EQ(a.base_vertices.rows(), 19158);
  ASSERT_EQ(a.body_vertices.size(), 13380u);
  for (int i = 0; i < 13380; ++i) ASSERT_EQ(a.body_vertices[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(a.body_triangles.rows(), 26756);  // 13 378 quads, two triangles each
  EXPECT_EQ(a.joint_names.size(), 326u);
  EXPECT_EQ(a.bones.size(), 163u);
  EXPECT_EQ(a.measure_names.size(), 20u);
  EXPECT_GE(a.measure_index("upperleg-height"), 0);
  EXPECT_GE(a.measure_index("hips-circ"), 0);
  // 36 universal + 12 ethnic + 72 height + 72 proportions + 2 per measure.
  EXPECT_EQ(a.targets.size(), 36u + 12u + 72u + 72u + 40u);
  // The average-muscle, average-weight universal targets are empty: the base mesh is that shape.
  for (const char* g : {"female", "male"}) {
    for (const char* age : {"young", "old"}) {
      const auto& t = a.targets[static_cast<std::size_t>(
          target_index(a, std::string("macrodetails/universal-") + g + "-" + age + "-averagemuscle-averageweight"))];
      EXPECT_EQ(t.count, 0u) << t.name;
    }
  }
  // Every other target moves something; all indices in range; three offsets per vertex.
  std::size_t entries = 0;
  ASSERT_EQ(a.target_deltas.size(), 3 * a.target_vertices.size());
  for (const auto& t : a.targets) {
    ASSERT_EQ(t.first, entries) << t.name;  // the targets' entries follow each other
    if (t.name.find("averagemuscle-averageweight") == std::string::npos ||
        t.factors.kind != TargetFactors::Kind::universal) {
      EXPECT_GT(t.count, 0u) << t.name;
    }
    for (int v : a.vertices_of(t)) ASSERT_TRUE(v >= 0 && v < 19158) << t.name;
    entries += t.count;
  }
  EXPECT_EQ(entries, a.target_vertices.size());
  std::cout << "[ info     ] " << entries << " target entries in " << a.targets.size() << " targets\n";
  // The first line of african-female-old.target: "0 .032 -.113 .201".
  const auto& af = a.targets[static_cast<std::size_t>(target_index(a, "macrodetails/african-female-old"))];
  ASSERT_GT(af.count, 0u);
  EXPECT_EQ(a.vertices_of(af)[0], 0);
  EXPECT_EQ(a.deltas_of(af)[0], 0.032f);
  EXPECT_EQ(a.deltas_of(af)[1], -0.113f);
  EXPECT_EQ(a.deltas_of(af)[2], 0.201f);
  // Bones: parents first, one root.
  int roots = 0;
  for (std::size_t b = 0; b < a.bones.size(); ++b) {
    EXPECT_LT(a.bones[b].parent, static_cast<int>(b));
    roots += a.bones[b].parent < 0;
  }
  EXPECT_EQ(roots, 1);
  EXPECT_EQ(a.bones[0].name, "root");
}

TEST(MakeHuman, QuadsSplitAlongTheirShorterDiagonal) {
  // Triangles 2k and 2k+1 are body quad k's halves: they share the quad's diagonal, which is
  // not longer than the other one (on the base mesh).
  const MakeHumanAssets& a = assets();
  const auto& T = a.body_triangles;
  const auto p = [&](int body_vertex) {
    return a.base_vertices.row(a.body_vertices[static_cast<std::size_t>(body_vertex)]).transpose().eval();
  };
  int strictly_shorter = 0;
  for (Eigen::Index k = 0; k < T.rows() / 2; ++k) {
    std::vector<int> t0{T(2 * k, 0), T(2 * k, 1), T(2 * k, 2)}, t1{T(2 * k + 1, 0), T(2 * k + 1, 1), T(2 * k + 1, 2)};
    std::vector<int> shared, other;
    for (int v : t0) (std::count(t1.begin(), t1.end(), v) ? shared : other).push_back(v);
    for (int v : t1) {
      if (!std::count(t0.begin(), t0.end(), v)) other.push_back(v);
    }
    ASSERT_EQ(shared.size(), 2u) << "quad " << k;
    ASSERT_EQ(other.size(), 2u) << "quad " << k;
    const double diagonal = (p(shared[0]) - p(shared[1])).norm(), across = (p(other[0]) - p(other[1])).norm();
    ASSERT_LE(diagonal, across) << "quad " << k;
    strictly_shorter += diagonal < across;
  }
  EXPECT_GT(strictly_shorter, 13000);
}

TEST(MakeHuman, WeightsNormalisedAndEveryBodyVertexWeighted) {
  const MakeHumanAssets& a = assets();
  const SkinWeights& w = a.weights;
  ASSERT_EQ(w.vertex_count(), 13380);
  std::set<int> weighted_bones;
  for (int v = 0; v < w.vertex_count(); ++v) {
    ASSERT_GT(w.influence_count(v), 0) << "vertex " << v;
    double sum = 0;
    for (int k = w.offsets[static_cast<std::size_t>(v)]; k < w.offsets[static_cast<std::size_t>(v) + 1]; ++k) {
      ASSERT_GE(w.weights[static_cast<std::size_t>(k)], 1e-4f);
      sum += w.weights[static_cast<std::size_t>(k)];
      weighted_bones.insert(w.bones[static_cast<std::size_t>(k)]);
    }
    ASSERT_NEAR(sum, 1.0, 1e-5) << "vertex " << v;
  }
  EXPECT_LE(w.max_influences(), 9);  // the facts doc: up to 9 influences on `body`
  EXPECT_GE(w.max_influences(), 4);
  std::cout << "[ info     ] " << weighted_bones.size() << " bones weight the skin, at most " << w.max_influences()
            << " influences per vertex\n";
  EXPECT_LE(weighted_bones.size(), 139u);  // 139 bones carry weights in the file, some only on helpers
  EXPECT_GT(weighted_bones.size(), 100u);
}

// ---- Instantiation ----------------------------------------------------------------------------

ShapeParameters base_shape() {
  ShapeParameters s;
  s.african = s.asian = s.caucasian = 0.0;
  return s;
}

TEST(MakeHuman, BaseMeshWithoutTargets) {
  const MakeHumanAssets& a = assets();
  // Only the empty average-muscle, average-weight universal targets have weight.
  const std::vector<double> w = target_weights(a, base_shape());
  int weighted = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i] == 0.0) continue;
    ++weighted;
    EXPECT_EQ(a.targets[i].count, 0u) << a.targets[i].name << " at weight " << w[i];
  }
  EXPECT_EQ(weighted, 2);  // female and male young
  const BodyTemplate t = instantiate(a, base_shape());
  EXPECT_TRUE(same_matrix(shaped_vertices(a, base_shape()), a.base_vertices));
  check_invariants(t);
  // The counted facts: y from -8.17 to 8.49 dm on `body`.
  const auto box = bounds(t);
  EXPECT_NEAR(box.min().y(), -0.817, 0.001);
  EXPECT_NEAR(box.max().y(), 0.849, 0.001);
  std::cout << "[ info     ] base mesh (no target): height " << height_of(t) << " m, volume " << mesh_volume(t)
            << " m^3\n";
  // The hip joint cubes: `joint-l-upper-leg` centred at x = +1.104 dm (facts doc, counted).
  const Eigen::Vector3d hip_l = joint(t, "upperleg01.L____head"), hip_r = joint(t, "upperleg01.R____head");
  EXPECT_NEAR(hip_l.z(), -0.11037, 1e-5);
  EXPECT_NEAR((hip_l - hip_r).norm(), 0.2207, 0.001);
  // p_osim = 0.1 (z, y, -x), vertex by vertex.
  for (int i = 0; i < 13380; i += 97) {
    const auto mh = a.base_vertices.row(i);
    EXPECT_DOUBLE_EQ(t.vertices(i, 0), 0.1 * mh(2));
    EXPECT_DOUBLE_EQ(t.vertices(i, 1), 0.1 * mh(1));
    EXPECT_DOUBLE_EQ(t.vertices(i, 2), -0.1 * mh(0));
  }
}

TEST(MakeHuman, DefaultBodyIsClosedOutwardAndOfHumanSize) {
  const MakeHumanAssets& a = assets();
  const auto t0 = std::chrono::steady_clock::now();
  const BodyTemplate t = instantiate(a, ShapeParameters{});
  std::cout << "[ info     ] instantiate (default shape) in " << seconds_since(t0) * 1000 << " ms\n";
  check_invariants(t);
  EXPECT_EQ(t.name, "makehuman");
  EXPECT_EQ(t.vertices.rows(), 13380);
  EXPECT_EQ(t.triangles.rows(), 26756);
  EXPECT_EQ(t.bones.size(), 163u);
  EXPECT_EQ(t.joints.size(), 326u);
  EXPECT_TRUE(t.markers.empty());
  const SurfaceEdges e = surface_edges(t.triangles);
  EXPECT_TRUE(e.closed_and_consistent()) << e.boundary_edges << " boundary, " << e.nonmanifold_edges
                                         << " non-manifold, " << e.misoriented_edges << " misoriented";
  EXPECT_EQ(e.edges, 26756 * 3 / 2);
  // Genus 0: V - E + F = 2.
  EXPECT_EQ(13380 - e.edges + 26756, 2);
  const double volume = mesh_volume(t);
  const double height = height_of(t);
  std::cout << "[ info     ] default body: height " << height << " m, volume " << volume << " m^3\n";
  // 0.055 m^3 (55 litres: a slender 1.66 m body); an independent count over base.obj's quads
  // with the six default ethnic targets gives the same.
  EXPECT_GT(volume, 0.05);
  EXPECT_LT(volume, 0.06);
  EXPECT_NEAR(height, 1.66, 0.015);
  // Every vertex's normals point away from the body's vertical axis on average: the outward
  // orientation is checked by the sign of the volume; here also locally on the thighs, where
  // the surface is nearly a cylinder.
  int outward = 0, tested = 0;
  const Eigen::Vector3d hip_l = joint(t, "upperleg01.L____head"), knee_l = joint(t, "lowerleg01.L____head");
  for (Eigen::Index f = 0; f < t.triangles.rows(); ++f) {
    const Eigen::Vector3d p0 = t.vertices.row(t.triangles(f, 0)), p1 = t.vertices.row(t.triangles(f, 1)),
                          p2 = t.vertices.row(t.triangles(f, 2));
    const Eigen::Vector3d c = (p0 + p1 + p2) / 3;
    const Eigen::Vector3d axis = (knee_l - hip_l).normalized();
    const double s = (c - hip_l).dot(axis);
    if (s < 0.15 || s > 0.3) continue;
    const Eigen::Vector3d radial = (c - hip_l) - s * axis;
    if (radial.norm() > 0.12) continue;  // the other leg or the hand
    ++tested;
    outward += (p1 - p0).cross(p2 - p0).dot(radial) > 0;
  }
  ASSERT_GT(tested, 100);
  EXPECT_EQ(outward, tested);
}

TEST(MakeHuman, HeightsOfYoungMaleAndFemale) {
  const MakeHumanAssets& a = assets();
  ShapeParameters male, female;
  male.gender = 1.0;
  female.gender = 0.0;
  const double hm = height_of(instantiate(a, male));
  const double hf = height_of(instantiate(a, female));
  std::cout << "[ info     ] young male " << hm << " m, young female " << hf << " m\n";
  EXPECT_NEAR(hm, 1.73, 0.02);
  EXPECT_NEAR(hf, 1.59, 0.02);
  // The height slider moves in the expected direction.
  ShapeParameters tall, short_;
  tall.height = 1.0;
  short_.height = 0.0;
  const double ht = height_of(instantiate(a, tall)), hs = height_of(instantiate(a, short_));
  std::cout << "[ info     ] height slider 0: " << hs << " m, 1: " << ht << " m\n";
  EXPECT_GT(ht, 1.66 + 0.05);
  EXPECT_LT(hs, 1.66 - 0.05);
}

TEST(MakeHuman, AxesAreOpenSims) {
  const MakeHumanAssets& a = assets();
  const BodyTemplate t = instantiate(a, ShapeParameters{});
  const Eigen::Vector3d hip_l = joint(t, "upperleg01.L____head"), hip_r = joint(t, "upperleg01.R____head");
  // Subject's left at -Z, right at +Z; mirror images of each other.
  EXPECT_LT(hip_l.z(), -0.05);
  EXPECT_GT(hip_r.z(), 0.05);
  EXPECT_NEAR(hip_l.z(), -hip_r.z(), 0.002);
  // The hip joint cubes are 22 cm apart on the base mesh (BaseMeshWithoutTargets); the default
  // ethnic targets bring them to 20.3 cm (an independent count over the target files agrees).
  std::cout << "[ info     ] default body: hip joint centres " << (hip_l - hip_r).norm() << " m apart\n";
  EXPECT_NEAR((hip_l - hip_r).norm(), 0.2028, 0.001);
  for (const char* side : {"L", "R"}) {
    const std::string s = side;
    const Eigen::Vector3d ankle = joint(t, "foot." + s + "____head");
    const Eigen::Vector3d toes = t.bones[static_cast<std::size_t>(bone_index(t, "toe3-1." + s))].head;
    const Eigen::Vector3d knee = joint(t, "lowerleg01." + s + "____head");
    EXPECT_GT(toes.x(), ankle.x() + 0.08) << side;  // toes forward of the ankle in +X
    EXPECT_GT(knee.y(), ankle.y() + 0.3) << side;   // Y up
    EXPECT_LT(ankle.y(), -0.6) << side;
  }
  // The head is on top and the face toward +X: the nose tip (front-most head vertex) lies
  // ahead of the head joint.
  const Eigen::Vector3d head = t.bones[static_cast<std::size_t>(bone_index(t, "head"))].head;
  EXPECT_GT(head.y(), 0.55);
  double front = -1;
  for (Eigen::Index v = 0; v < t.vertices.rows(); ++v) {
    if (t.vertices(v, 1) > head.y()) front = std::max(front, t.vertices(v, 0));
  }
  EXPECT_GT(front, head.x() + 0.08);
  // Bones: head and tail are their joints; a child starts where (or near where) its parent is.
  for (const TemplateBone& b : t.bones) {
    EXPECT_GT((b.tail - b.head).norm(), 1e-4) << b.name;
  }
  const auto& thigh = t.bones[static_cast<std::size_t>(bone_index(t, "upperleg01.L"))];
  EXPECT_EQ(thigh.head, hip_l);
}

TEST(MakeHuman, RollReferencesLieOffTheBone) {
  const BodyTemplate t = instantiate(assets(), ShapeParameters{});
  int defined = 0;
  for (const TemplateBone& b : t.bones) {
    if (!b.roll_reference.allFinite()) continue;
    ++defined;
    const Eigen::Vector3d y = (b.tail - b.head).normalized();
    const Eigen::Vector3d r = b.roll_reference - b.head;
    // Perpendicular to the bone, at one bone length.
    EXPECT_NEAR(r.dot(y), 0.0, 1e-9) << b.name;
    EXPECT_NEAR(r.norm(), (b.tail - b.head).norm(), 1e-9) << b.name;
  }
  EXPECT_GT(defined, 150);
  // The knee's rotation plane contains hip, ankle and toe: the shank's x axis (the plane's
  // normal) points sideways, so its roll reference lies in the sagittal plane (small z offset).
  const auto& shank = t.bones[static_cast<std::size_t>(bone_index(t, "lowerleg01.L"))];
  ASSERT_TRUE(shank.roll_reference.allFinite());
  const Eigen::Vector3d x =
      (shank.tail - shank.head).normalized().cross(shank.roll_reference - shank.head).normalized();
  EXPECT_GT(std::abs(x.z()), 0.9);
}

TEST(MakeHuman, JointsFollowTheShape) {
  const MakeHumanAssets& a = assets();
  ShapeParameters tall;
  tall.height = 1.0;
  const BodyTemplate t0 = instantiate(a, ShapeParameters{});
  const BodyTemplate t1 = instantiate(a, tall);
  const Eigen::Vector3d h0 = joint(t0, "upperleg01.L____head"), h1 = joint(t1, "upperleg01.L____head");
  std::cout << "[ info     ] hip joint y: default " << h0.y() << " m, height 1: " << h1.y() << " m\n";
  // The height targets keep the feet where they are (the soles move by 2 mm) and stretch the
  // body upward: the hips rise.
  EXPECT_GT(h1.y(), h0.y() + 0.1);
  EXPECT_NEAR(bounds(t1).min().y(), bounds(t0).min().y(), 0.01);
  const Eigen::Vector3d k0 = joint(t0, "lowerleg01.L____head"), k1 = joint(t1, "lowerleg01.L____head");
  EXPECT_GT((h1 - k1).norm(), (h0 - k0).norm() + 0.01);  // a longer thigh
  // The joint is the mean of its (shaped) vertices.
  const MatrixX3dR v = shaped_vertices(a, tall);
  const int j = a.joint_index("upperleg01.L____head");
  ASSERT_GE(j, 0);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int b = a.joint_offsets[static_cast<std::size_t>(j)], e = a.joint_offsets[static_cast<std::size_t>(j) + 1];
  EXPECT_EQ(e - b, 8);  // a joint cube
  for (int k = b; k < e; ++k) mean += v.row(a.joint_vertices[static_cast<std::size_t>(k)]).transpose();
  EXPECT_TRUE(makehuman_to_opensim(mean / (e - b)).isApprox(h1, 1e-12));
  // The cube's vertices are helpers (not skin) and they moved.
  for (int k = b; k < e; ++k) {
    const int vi = a.joint_vertices[static_cast<std::size_t>(k)];
    EXPECT_GE(vi, 13380);
    EXPECT_GT((v.row(vi) - a.base_vertices.row(vi)).norm(), 1e-3);
  }
}

// ---- Target weights ---------------------------------------------------------------------------

TEST(MakeHuman, TargetWeightsAreProductsOfFactors) {
  const MakeHumanAssets& a = assets();
  ShapeParameters s;
  s.gender = 0.3, s.age = 0.75, s.muscle = 0.8, s.weight = 0.2, s.height = 0.9, s.proportions = 0.1;
  s.african = 0.2, s.asian = 0.5, s.caucasian = 0.3;
  s.measures["upperleg-height"] = -0.4;
  s.measures["waist-circ"] = 0.25;
  const std::vector<double> w = target_weights(a, s);
  const auto at = [&](const std::string& n) { return w[static_cast<std::size_t>(target_index(a, n))]; };
  // female 0.7, male 0.3; old 0.5, young 0.5; muscle max 0.6, average 0.4, min 0;
  // weight min 0.6, average 0.4, max 0; height max 0.8; proportions uncommon 0.8.
  EXPECT_DOUBLE_EQ(at("macrodetails/universal-female-old-maxmuscle-minweight"), 0.7 * 0.5 * 0.6 * 0.6);
  EXPECT_DOUBLE_EQ(at("macrodetails/universal-male-young-averagemuscle-averageweight"), 0.3 * 0.5 * 0.4 * 0.4);
  EXPECT_DOUBLE_EQ(at("macrodetails/universal-male-young-minmuscle-averageweight"), 0.0);
  EXPECT_DOUBLE_EQ(at("macrodetails/universal-male-young-averagemuscle-maxweight"), 0.0);
  EXPECT_DOUBLE_EQ(at("macrodetails/asian-male-old"), 0.5 * 0.3 * 0.5);
  EXPECT_DOUBLE_EQ(at("macrodetails/height/female-young-maxmuscle-averageweight-maxheight"),
                   0.7 * 0.5 * 0.6 * 0.4 * 0.8);
  EXPECT_DOUBLE_EQ(at("macrodetails/height/female-young-maxmuscle-averageweight-minheight"), 0.0);
  EXPECT_DOUBLE_EQ(at("macrodetails/proportions/male-old-averagemuscle-minweight-uncommonproportions"),
                   0.3 * 0.5 * 0.4 * 0.6 * 0.8);
  EXPECT_DOUBLE_EQ(at("macrodetails/proportions/male-old-averagemuscle-minweight-idealproportions"), 0.0);
  EXPECT_DOUBLE_EQ(at("measure/measure-upperleg-height-decr"), 0.4);
  EXPECT_DOUBLE_EQ(at("measure/measure-upperleg-height-incr"), 0.0);
  EXPECT_DOUBLE_EQ(at("measure/measure-waist-circ-incr"), 0.25);
  EXPECT_DOUBLE_EQ(at("measure/measure-neck-circ-incr"), 0.0);
  // The universal weights partition unity (gender x age x muscle x weight).
  double universal = 0;
  for (std::size_t i = 0; i < a.targets.size(); ++i) {
    if (a.targets[i].factors.kind == TargetFactors::Kind::universal) universal += w[i];
  }
  EXPECT_NEAR(universal, 1.0, 1e-12);
  // Below 25 years only the young targets exist: young = 1 whatever the age.
  ShapeParameters child = s;
  child.age = 0.2;
  const std::vector<double> wc = target_weights(a, child);
  EXPECT_DOUBLE_EQ(
      wc[static_cast<std::size_t>(target_index(a, "macrodetails/universal-female-young-maxmuscle-minweight"))],
      0.7 * 1.0 * 0.6 * 0.6);
  EXPECT_DOUBLE_EQ(
      wc[static_cast<std::size_t>(target_index(a, "macrodetails/universal-female-old-maxmuscle-minweight"))], 0.0);
}

TEST(MakeHuman, BadShapeParametersAreInputErrors) {
  const MakeHumanAssets& a = assets();
  ShapeParameters s;
  s.gender = 1.2;
  expect_input_error([&] { target_weights(a, s); }, "gender");
  s = ShapeParameters{};
  s.age = std::nan("");
  expect_input_error([&] { instantiate(a, s); }, "age");
  s = ShapeParameters{};
  s.measures["upperleg-height"] = 1.5;
  expect_input_error([&] { instantiate(a, s); }, "upperleg-height");
  s = ShapeParameters{};
  s.measures["tail-length"] = 0.5;
  expect_input_error([&] { instantiate(a, s); }, "unknown measure \"tail-length\"");
}

// ---- The shape Jacobian -----------------------------------------------------------------------

double max_abs_diff(const MatrixX3dR& a, const MatrixX3dR& b) { return (a - b).cwiseAbs().maxCoeff(); }

MatrixX3dR joint_matrix(const BodyTemplate& t) {
  MatrixX3dR m(static_cast<Eigen::Index>(t.joints.size()), 3);
  for (std::size_t j = 0; j < t.joints.size(); ++j)
    m.row(static_cast<Eigen::Index>(j)) = t.joints[j].second.transpose();
  return m;
}

TEST(MakeHuman, ShapeJacobianIsExactOffTheKinks) {
  const MakeHumanAssets& a = assets();
  ShapeParameters s;
  s.gender = 0.3, s.age = 0.7, s.muscle = 0.65, s.weight = 0.3, s.height = 0.8, s.proportions = 0.6;
  s.african = 0.2, s.asian = 0.3, s.caucasian = 0.5;
  for (const auto& m : a.measure_names) s.measures[m] = 0.2;
  s.measures["hips-circ"] = -0.3;
  const auto t0 = std::chrono::steady_clock::now();
  const ShapeLinearization lin = linearize_shape(a, s);
  std::cout << "[ info     ] linearize_shape (" << lin.parameters.size() << " parameters) in "
            << seconds_since(t0) * 1000 << " ms\n";
  ASSERT_EQ(lin.parameters, shape_parameter_names(a));
  ASSERT_EQ(lin.d_vertices.rows(), 3 * 13380);
  ASSERT_EQ(lin.d_joints.rows(), 3 * 326);
  const BodyTemplate at = instantiate(a, s);
  EXPECT_LT(max_abs_diff(lin.vertices, at.vertices), 1e-12);
  EXPECT_LT(max_abs_diff(lin.joints, joint_matrix(at)), 1e-12);
  // One parameter at a time, staying on its side of the kinks: exactly linear.
  const double h = 0.05;
  for (Eigen::Index i = 0; i < lin.at.size(); ++i) {
    Eigen::VectorXd p = lin.at;
    p(i) += h;  // every parameter of `s` stays within its bounds and on its side of 0.5 (or 0)
    const BodyTemplate moved = instantiate(a, shape_parameters_from_vector(a, p));
    const double dv = max_abs_diff(predict_vertices(lin, p), moved.vertices);
    const double dj = max_abs_diff(predict_joints(lin, p), joint_matrix(moved));
    EXPECT_LT(dv, 1e-9) << lin.parameters[static_cast<std::size_t>(i)];
    EXPECT_LT(dj, 1e-9) << lin.parameters[static_cast<std::size_t>(i)];
    // The parameter does move the body (every one does, by more than 0.1 mm somewhere).
    EXPECT_GT(max_abs_diff(moved.vertices, at.vertices), 1e-4) << lin.parameters[static_cast<std::size_t>(i)];
  }
}

TEST(MakeHuman, ShapeJacobianAtTheDefaultIsTheCentralDifference) {
  const MakeHumanAssets& a = assets();
  const ShapeParameters s;  // every slider at its kink (0.5), measures at 0
  const ShapeLinearization lin = linearize_shape(a, s);
  const double h = 0.1;
  for (Eigen::Index i = 0; i < lin.at.size(); ++i) {
    Eigen::VectorXd plus = lin.at, minus = lin.at;
    plus(i) += h;
    minus(i) -= h;
    const BodyTemplate tp = instantiate(a, shape_parameters_from_vector(a, plus));
    const BodyTemplate tm = instantiate(a, shape_parameters_from_vector(a, minus));
    const MatrixX3dR central = (tp.vertices - tm.vertices) / (2 * h);
    MatrixX3dR column(13380, 3);
    for (Eigen::Index v = 0; v < 13380; ++v) {
      for (int k = 0; k < 3; ++k) column(v, k) = lin.d_vertices(3 * v + k, i);
    }
    EXPECT_LT(max_abs_diff(column, central), 1e-9) << lin.parameters[static_cast<std::size_t>(i)];
  }
  // The age slider has no effect below 0.5, so its derivative there is half the upper one.
  ShapeParameters older;
  older.age = 0.75;
  const ShapeLinearization upper = linearize_shape(a, older);
  ASSERT_GT(upper.d_vertices.col(1).norm(), 0.0);
  EXPECT_NEAR(lin.d_vertices.col(1).norm() / upper.d_vertices.col(1).norm(), 0.5, 1e-9);
  // Round trip of the parameter vector.
  EXPECT_TRUE(shape_parameter_vector(a, shape_parameters_from_vector(a, lin.at)) == lin.at);
  EXPECT_EQ(shape_parameter_lower_bounds(a).size(), lin.at.size());
  EXPECT_EQ(shape_parameter_upper_bounds(a)(0), 1.0);
  EXPECT_EQ(shape_parameter_lower_bounds(a)(9), -1.0);
}

// ---- The cache --------------------------------------------------------------------------------

TEST(MakeHuman, CacheRoundTripsBitIdentically) {
  const fs::path cache = test::scratch_dir("makehuman-cache-roundtrip");
  CacheReport r;
  auto t0 = std::chrono::steady_clock::now();
  const MakeHumanAssets built = load_makehuman_cached(data_dir(), cache, &r);
  const double cold = seconds_since(t0);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::built);
  EXPECT_TRUE(r.warning.empty()) << r.warning;
  ASSERT_TRUE(fs::is_regular_file(r.file));
  EXPECT_EQ(r.file.parent_path(), cache);
  EXPECT_EQ(r.file.filename().string().rfind("makehuman-hm08-", 0), 0u);
  EXPECT_EQ(r.file.extension(), ".bin");
  double best = 1e9;
  MakeHumanAssets cached;
  for (int i = 0; i < 3; ++i) {
    t0 = std::chrono::steady_clock::now();
    cached = load_makehuman_cached(data_dir(), cache, &r);
    best = std::min(best, seconds_since(t0));
    EXPECT_EQ(r.outcome, CacheReport::Outcome::hit);
  }
  t0 = std::chrono::steady_clock::now();
  const BodyTemplate t = instantiate(cached, ShapeParameters{});
  const double inst = seconds_since(t0);
  std::cout << "[ info     ] text load + cache write " << cold * 1000 << " ms; cache file "
            << fs::file_size(r.file) / 1e6 << " MB; cached load " << best * 1000 << " ms; instantiate " << inst * 1000
            << " ms\n";
  expect_identical(assets(), built);
  expect_identical(assets(), cached);
  const BodyTemplate ref = instantiate(assets(), ShapeParameters{});
  EXPECT_TRUE(same_matrix(t.vertices, ref.vertices));
  // The cache is much faster than the text (about 15x here; asserted loosely, the machine is shared).
  EXPECT_LT(best, cold / 4);
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(cache)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(MakeHuman, CacheIsRebuiltWhenASourceChanges) {
  const std::string changed = "targets/measure/measure-calf-circ-incr.target";
  const fs::path data = linked_data_dir("makehuman-cache-stale", {changed});
  const fs::path cache = data.parent_path() / "cache";
  CacheReport r;
  load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::built);
  load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::hit);
  // A new modification time alone.
  fs::last_write_time(data / changed, fs::last_write_time(data / changed) + std::chrono::seconds(10));
  load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::rebuilt_stale);
  load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::hit);
  // A new value (and size): the rebuilt cache holds it.
  const auto mtime = fs::last_write_time(data / changed);
  {
    std::ofstream out(data / changed, std::ios::app);
    out << "# a comment\n";
  }
  const MakeHumanAssets a = load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::rebuilt_stale);
  expect_identical(assets(), a);  // a comment changes nothing
  {
    std::ofstream out(data / changed, std::ios::trunc);
    // 1e-4 has no exact thousandths: this target is cached as floats, not as int16 thousandths.
    out << "# one vertex only\n100 1.5 -2.25 1e-4\n";
  }
  fs::last_write_time(data / changed, mtime);  // even with the old time stamp: the size differs
  const MakeHumanAssets b = load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::rebuilt_stale);
  const auto& t = b.targets[static_cast<std::size_t>(target_index(b, "measure/measure-calf-circ-incr"))];
  ASSERT_EQ(t.count, 1u);
  EXPECT_EQ(b.vertices_of(t)[0], 100);
  EXPECT_EQ(std::vector<float>(b.deltas_of(t).begin(), b.deltas_of(t).end()),
            (std::vector<float>{1.5f, -2.25f, 1e-4f}));
  const MakeHumanAssets c = load_makehuman_cached(data, cache, &r);
  EXPECT_EQ(r.outcome, CacheReport::Outcome::hit);
  expect_identical(b, c);
  EXPECT_EQ(c.deltas_of(c.targets[static_cast<std::size_t>(target_index(c, "measure/measure-calf-circ-incr"))])[2],
            1e-4f);
}

TEST(MakeHuman, CorruptCacheIsRebuiltNotTrusted) {
  const fs::path cache = test::scratch_dir("makehuman-cache-corrupt");
  CacheReport r;
  load_makehuman_cached(data_dir(), cache, &r);
  ASSERT_EQ(r.outcome, CacheReport::Outcome::built);
  const fs::path file = r.file;
  const auto size = fs::file_size(file);
  const std::function<void()> damages[] = {
      [&] { fs::resize_file(file, size / 2); },  // truncated
      [&] { fs::resize_file(file, 20); },        // inside the header
      [&] { fs::resize_file(file, 0); },         // empty
      [&] {                                      // one byte flipped in the payload
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(static_cast<std::streamoff>(size * 2 / 3));
        char c = 0;
        f.seekg(static_cast<std::streamoff>(size * 2 / 3));
        f.read(&c, 1);
        f.seekp(static_cast<std::streamoff>(size * 2 / 3));
        c = static_cast<char>(c ^ 0x10);
        f.write(&c, 1);
      },
      [&] {  // another format version
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(8);
        const char v[4] = {99, 0, 0, 0};
        f.write(v, 4);
      },
      [&] {  // garbage
        std::ofstream f(file, std::ios::binary | std::ios::trunc);
        for (int i = 0; i < 100000; ++i) f.put(static_cast<char>(i * 7919));
      },
  };
  for (std::size_t k = 0; k < std::size(damages); ++k) {
    damages[k]();
    const MakeHumanAssets a = load_makehuman_cached(data_dir(), cache, &r);
    EXPECT_EQ(r.outcome, CacheReport::Outcome::rebuilt_corrupt) << "damage " << k;
    expect_identical(assets(), a);
    EXPECT_EQ(fs::file_size(file), size) << "damage " << k;
    load_makehuman_cached(data_dir(), cache, &r);
    EXPECT_EQ(r.outcome, CacheReport::Outcome::hit) << "damage " << k;
  }
}

TEST(MakeHuman, UnwritableCacheIsAWarningNotAnError) {
  const fs::path scratch = test::scratch_dir("makehuman-cache-unwritable");
  std::ofstream(scratch / "a-file") << "not a folder\n";
  CacheReport r;
  const MakeHumanAssets a = load_makehuman_cached(data_dir(), scratch / "a-file" / "cache", &r);
  EXPECT_FALSE(r.warning.empty());
  EXPECT_EQ(a.base_vertices.rows(), 19158);
}

TEST(MakeHuman, DefaultCacheDirFollowsXdg) {
  const char* old = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old ? old : "";
  ::setenv("XDG_CACHE_HOME", "/some/where", 1);
  EXPECT_EQ(default_cache_dir(), fs::path("/some/where/osimskin"));
  ::setenv("XDG_CACHE_HOME", "relative/is/ignored", 1);
  EXPECT_NE(default_cache_dir(), fs::path("relative/is/ignored/osimskin"));
  if (old) {
    ::setenv("XDG_CACHE_HOME", saved.c_str(), 1);
  } else {
    ::unsetenv("XDG_CACHE_HOME");
  }
}

// ---- Bad asset folders --------------------------------------------------------------------------

TEST(MakeHuman, MissingAssetIsAnInputErrorNamingIt) {
  for (const std::string missing :
       {"targets/measure/measure-calf-circ-incr.target", "3dobjs/base.obj", "rigs/default_weights.mhw",
        "targets/macrodetails/height/male-old-maxmuscle-maxweight-maxheight.target",
        "modifiers/measurement_modifiers.json"}) {
    const fs::path data = linked_data_dir("makehuman-missing", {}, {missing});
    for (int cached = 0; cached < 2; ++cached) {
      try {
        if (cached) {
          load_makehuman_cached(data, data.parent_path() / "cache");
        } else {
          load_makehuman_assets(data);
        }
        ADD_FAILURE() << "no error for a missing " << missing;
      } catch (const InputError& e) {
        EXPECT_EQ(fs::path(e.file()), data / missing) << e.what();
        EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
      }
    }
  }
  expect_input_error([] { load_makehuman_assets(data_dir() / "no-such-folder"); }, "not a folder");
}

TEST(MakeHuman, MalformedAssetsAreInputErrors) {
  const std::string target = "targets/measure/measure-neck-circ-decr.target";
  const std::string skeleton = "rigs/default.mhskel";
  const fs::path data = linked_data_dir("makehuman-malformed", {target, skeleton});
  {
    std::ofstream out(data / target, std::ios::trunc);
    out << "# comment\n12 0.1 0.2 0.3\n13 0.1 zero 0.3\n";
  }
  expect_input_error([&] { load_makehuman_assets(data); }, "measure-neck-circ-decr.target:3:");
  {
    std::ofstream out(data / target, std::ios::trunc);
    out << "19158 0.1 0.2 0.3\n";
  }
  expect_input_error([&] { load_makehuman_assets(data); }, "out of range");
  {
    std::ofstream out(data / target, std::ios::trunc);
    out << "5 0.1 0.2\n";
  }
  expect_input_error([&] { load_makehuman_assets(data); }, "three offsets");
  fs::remove(data / target);
  fs::create_symlink(data_dir() / target, data / target);
  {
    std::ofstream out(data / skeleton, std::ios::trunc);
    out << "{\"bones\": {\"root\": {\"head\": \"nowhere\", \"tail\": \"nowhere\", \"parent\": null}}, \"joints\": {}}";
  }
  expect_input_error([&] { load_makehuman_assets(data); }, "must name a joint");
  {
    std::ofstream out(data / skeleton, std::ios::trunc);
    out << "{\"bones\": ";
  }
  expect_input_error([&] { load_makehuman_assets(data); }, "not valid JSON");
}

}  // namespace
}  // namespace osimskin::body
