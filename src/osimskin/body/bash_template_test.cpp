// Tests for BASH's baseline model as a template (body/bash_template.hpp), on the shared copy of
// mad-lab-fau/BASH-Model's data/baselineModel and on damaged copies made here.
#include "osimskin/body/bash_template.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include "osimskin/core/error.hpp"
#include "support/input_error.hpp"
#include "support/test_data.hpp"

namespace osimskin::body {
namespace {

namespace fs = std::filesystem;

fs::path model_dir() { return test::data("bash-model/data/baselineModel"); }

const BodyTemplate& bash() {
  static const BodyTemplate t = [] {
    const auto t0 = std::chrono::steady_clock::now();
    BodyTemplate x = load_bash_template(model_dir());
    std::cout << "[ info     ] BASH baseline model read in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1000 << " ms\n";
    return x;
  }();
  return t;
}

const std::vector<std::string> kJoints = {
    "pelvis",  "torso",   "humerus_r", "ulna_r",  "radius_r", "hand_r",  "humerus_l", "ulna_l",  "radius_l", "hand_l",
    "femur_r", "tibia_r", "talus_r",   "calcn_r", "toes_r",   "femur_l", "tibia_l",   "talus_l", "calcn_l",  "toes_l"};

const TemplateBone& bone(const std::string& name) {
  const int b = bone_index(bash(), name);
  EXPECT_GE(b, 0) << name;
  return bash().bones[static_cast<std::size_t>(std::max(b, 0))];
}

Eigen::Vector3d marker(const std::string& name) {
  const auto m = marker_position(bash(), name);
  EXPECT_TRUE(m.has_value()) << name;
  return m.value_or(Eigen::Vector3d::Zero());
}

TEST(BashTemplate, CountsAndStructure) {
  const BodyTemplate& t = bash();
  check_invariants(t);
  EXPECT_EQ(t.name, "bash");
  EXPECT_EQ(t.vertices.rows(), 12500);
  EXPECT_EQ(t.triangles.rows(), 24996);
  const SurfaceEdges e = surface_edges(t.triangles);
  EXPECT_TRUE(e.closed_and_consistent()) << e.boundary_edges << " boundary, " << e.misoriented_edges << " misoriented";
  EXPECT_EQ(12500 - e.edges + 24996, 2);  // genus 0
  const double volume = mesh_volume(t);
  const auto box = bounds(t);
  std::cout << "[ info     ] BASH skin: height " << box.sizes().y() << " m (y " << box.min().y() << " .. "
            << box.max().y() << "), width " << box.sizes().z() << " m, volume " << volume << " m^3\n";
  EXPECT_GT(volume, 0.05);
  EXPECT_LT(volume, 0.12);
  // Metres, Y up: a standing adult, arms out to the sides (A-pose), longest along y.
  EXPECT_GT(box.sizes().y(), 1.6);
  EXPECT_LT(box.sizes().y(), 2.0);
  EXPECT_GT(box.sizes().y(), box.sizes().x() * 3);
  EXPECT_GT(box.sizes().y(), box.sizes().z());
  EXPECT_NE(t.notes.find("runMaD_Scaled.osim"), std::string::npos) << t.notes;
}

TEST(BashTemplate, BonesInIndexOrderWithTheirHierarchy) {
  const BodyTemplate& t = bash();
  ASSERT_EQ(t.bones.size(), kJoints.size());
  for (std::size_t i = 0; i < kJoints.size(); ++i) EXPECT_EQ(t.bones[i].name, kJoints[i]);
  const std::vector<std::pair<std::string, std::string>> parent_of = {
      {"pelvis", ""},         {"torso", "pelvis"},    {"humerus_r", "torso"}, {"ulna_r", "humerus_r"},
      {"radius_r", "ulna_r"}, {"hand_r", "radius_r"}, {"humerus_l", "torso"}, {"ulna_l", "humerus_l"},
      {"radius_l", "ulna_l"}, {"hand_l", "radius_l"}, {"femur_r", "pelvis"},  {"tibia_r", "femur_r"},
      {"talus_r", "tibia_r"}, {"calcn_r", "talus_r"}, {"toes_r", "calcn_r"},  {"femur_l", "pelvis"},
      {"tibia_l", "femur_l"}, {"talus_l", "tibia_l"}, {"calcn_l", "talus_l"}, {"toes_l", "calcn_l"}};
  for (const auto& [child, parent] : parent_of) {
    EXPECT_EQ(bone(child).parent, parent.empty() ? -1 : bone_index(t, parent)) << child;
  }
  ASSERT_EQ(t.joints.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(t.joints[i].first, kJoints[i]);
    EXPECT_EQ(t.joints[i].second, t.bones[i].head);
  }
}

TEST(BashTemplate, JointPositionsArePlausible) {
  for (const std::string side : {"r", "l"}) {
    const double sign = side == "r" ? 1.0 : -1.0;  // right at +Z
    const TemplateBone& hip = bone("femur_" + side);
    const TemplateBone& knee = bone("tibia_" + side);
    const TemplateBone& ankle = bone("talus_" + side);
    const TemplateBone& toes = bone("toes_" + side);
    const TemplateBone& shoulder = bone("humerus_" + side);
    const TemplateBone& elbow = bone("ulna_" + side);
    const TemplateBone& wrist = bone("hand_" + side);
    EXPECT_GT(hip.head.z() * sign, 0.05) << side;
    EXPECT_GT(knee.head.z() * sign, 0.05) << side;
    EXPECT_GT(shoulder.head.z() * sign, 0.1) << side;
    EXPECT_GT(bone("pelvis").head.y(), knee.head.y() + 0.3) << side;  // pelvis above the knees
    EXPECT_GT(hip.head.y(), knee.head.y() + 0.3) << side;
    EXPECT_GT(knee.head.y(), ankle.head.y() + 0.3) << side;
    EXPECT_GT(shoulder.head.y(), elbow.head.y() + 0.15) << side;
    EXPECT_GT(elbow.head.y(), wrist.head.y() + 0.1) << side;
    EXPECT_GT(toes.head.x(), ankle.head.x() + 0.05) << side;  // toes forward in +X
    // Thigh and shank lengths of an adult.
    EXPECT_NEAR((knee.head - hip.head).norm(), 0.43, 0.05) << side;
    EXPECT_NEAR((ankle.head - knee.head).norm(), 0.5, 0.06) << side;
    // Chains are connected: the femur ends where the tibia starts.
    EXPECT_LT((hip.tail - knee.head).norm(), 1e-6) << side;
    EXPECT_LT((shoulder.tail - elbow.head).norm(), 1e-6) << side;
    // Joints lie inside the body's bounds, below the top of the head.
    EXPECT_TRUE(bounds(bash()).contains(hip.head)) << side;
  }
  // The torso's tail (Blender's tip) reaches the neck, near the C7 marker's height.
  EXPECT_NEAR(bone("torso").tail.y(), marker("C7").y(), 0.05);
  // Every bone has a length and a roll reference off its axis.
  for (const TemplateBone& b : bash().bones) {
    EXPECT_GT((b.tail - b.head).norm(), 0.02) << b.name;
    ASSERT_TRUE(b.roll_reference.allFinite()) << b.name;
    EXPECT_NEAR((b.roll_reference - b.head).dot((b.tail - b.head).normalized()), 0.0, 1e-9) << b.name;
  }
}

TEST(BashTemplate, WeightsSumToOne) {
  const SkinWeights& w = bash().weights;
  ASSERT_EQ(w.vertex_count(), 12500);
  std::set<int> used;
  for (int v = 0; v < w.vertex_count(); ++v) {
    ASSERT_GT(w.influence_count(v), 0) << v;
    double sum = 0;
    for (int k = w.offsets[static_cast<std::size_t>(v)]; k < w.offsets[static_cast<std::size_t>(v) + 1]; ++k) {
      sum += w.weights[static_cast<std::size_t>(k)];
      used.insert(w.bones[static_cast<std::size_t>(k)]);
    }
    ASSERT_NEAR(sum, 1.0, 1e-6) << v;
  }
  EXPECT_LE(w.max_influences(), 4);  // BASH's vertex shader takes four
  EXPECT_EQ(used.size(), 20u);
  // A vertex at the bottom of the right foot follows the right foot's bones.
  Eigen::Index lowest = 0;
  for (Eigen::Index v = 0; v < bash().vertices.rows(); ++v) {
    if (bash().vertices(v, 2) > 0 && bash().vertices(v, 1) < bash().vertices(lowest, 1)) lowest = v;
  }
  const auto b = w.bones[static_cast<std::size_t>(w.offsets[static_cast<std::size_t>(lowest)])];
  const std::string n = bash().bones[static_cast<std::size_t>(b)].name;
  EXPECT_TRUE(n == "calcn_r" || n == "toes_r" || n == "talus_r") << n;
}

TEST(BashTemplate, MarkersOnTheSkin) {
  const BodyTemplate& t = bash();
  EXPECT_EQ(t.markers.size(), 46u);
  std::set<std::string> names;
  for (const auto& [n, p] : t.markers) names.insert(n);
  EXPECT_EQ(names.size(), 46u);
  for (const char* n : {"RASI", "LASI", "SACR", "C7", "CLAV", "STRN", "RSHO", "LSHO", "KneL", "LKneL", "Hee", "LHee"}) {
    EXPECT_TRUE(names.count(n)) << n;
  }
  EXPECT_GT(marker("RASI").z(), 0.05);
  EXPECT_LT(marker("LASI").z(), -0.05);
  EXPECT_GT(marker("RASI").x(), marker("SACR").x() + 0.1);  // front of the pelvis in +X
  EXPECT_GT(marker("C7").y(), marker("SACR").y() + 0.3);
  // Each marker sits on (or just off) the skin: within 5 cm of a vertex (the heel marker is the
  // farthest, 4.3 cm), most within 2 cm.
  int close = 0;
  for (const auto& [n, p] : t.markers) {
    double best = 1e9;
    for (Eigen::Index v = 0; v < t.vertices.rows(); ++v)
      best = std::min(best, (t.vertices.row(v).transpose() - p).norm());
    EXPECT_LT(best, 0.05) << n;
    close += best < 0.02;
  }
  EXPECT_GT(close, 30);
}

// ---- Damaged folders ----------------------------------------------------------------------------

const std::vector<std::string> kFiles = {"fix_mesh.obj",
                                         "fix_weights_numVertex.txt",
                                         "fix_weights_jointIDs.txt",
                                         "fix_weights_values.txt",
                                         "markers.obj",
                                         "baselineModel.dae",
                                         "info.txt"};

// A folder of links to the shared files, with `copied` as writable copies and `left_out` absent.
fs::path linked_model_dir(const std::string& name, const std::set<std::string>& copied,
                          const std::set<std::string>& left_out = {}) {
  const fs::path out = test::scratch_dir(name);
  for (const auto& f : kFiles) {
    if (left_out.count(f)) continue;
    if (copied.count(f)) {
      fs::copy_file(model_dir() / f, out / f);
      fs::permissions(out / f, fs::perms::owner_write, fs::perm_options::add);
    } else {
      fs::create_symlink(model_dir() / f, out / f);
    }
  }
  return out;
}

// An InputError naming the fragment, about the file.
void expect_input_error(const std::function<void()>& f, const fs::path& file, const std::string& fragment) {
  if (const auto e = test::expect_input_error(f, fragment)) {
    EXPECT_EQ(fs::path(e->file()), file) << e->what();
  }
}

TEST(BashTemplate, MissingFilesAreInputErrorsNamingThem) {
  for (const auto& f : kFiles) {
    if (f == "info.txt") continue;  // optional
    const fs::path dir = linked_model_dir("bash-missing", {}, {f});
    expect_input_error([&] { load_bash_template(dir); }, dir / f, "missing");
  }
  const fs::path dir = linked_model_dir("bash-no-info", {}, {"info.txt"});
  EXPECT_TRUE(load_bash_template(dir).notes.empty());
  EXPECT_THROW(load_bash_template(model_dir() / "nothing-here"), InputError);
}

void replace_first_token(const fs::path& file, const std::string& token) {
  std::string text;
  {
    std::ifstream in(file);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto end = text.find_first_of(" \n");
  text = token + text.substr(end);
  std::ofstream(file, std::ios::trunc) << text;
}

TEST(BashTemplate, MalformedFilesAreInputErrors) {
  {
    const fs::path dir = linked_model_dir("bash-bad-count", {"fix_weights_values.txt"});
    replace_first_token(dir / "fix_weights_values.txt", "23953");
    expect_input_error([&] { load_bash_template(dir); }, dir / "fix_weights_values.txt", "announces 23953");
  }
  {
    const fs::path dir = linked_model_dir("bash-bad-count2", {"fix_weights_numVertex.txt"});
    replace_first_token(dir / "fix_weights_numVertex.txt", "12499");
    expect_input_error([&] { load_bash_template(dir); }, dir / "fix_weights_numVertex.txt", "more entries");
  }
  {
    const fs::path dir = linked_model_dir("bash-bad-joint", {"fix_weights_jointIDs.txt"});
    // "47904\n13 0 14 1 ...": make the first joint index 20 (there are 20 joints, 0..19).
    std::string text;
    {
      std::ifstream in(dir / "fix_weights_jointIDs.txt");
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const auto first = text.find("13 0");
    ASSERT_NE(first, std::string::npos);
    text.replace(first, 2, "20");
    std::ofstream(dir / "fix_weights_jointIDs.txt", std::ios::trunc) << text;
    expect_input_error([&] { load_bash_template(dir); }, dir / "fix_weights_jointIDs.txt", "joint index 20");
  }
  {
    const fs::path dir = linked_model_dir("bash-bad-number", {"fix_weights_values.txt"});
    std::ofstream(dir / "fix_weights_values.txt", std::ios::app) << " x";
    expect_input_error([&] { load_bash_template(dir); }, dir / "fix_weights_values.txt", "expected a finite number");
  }
  {
    const fs::path dir = linked_model_dir("bash-bad-dae", {"baselineModel.dae"});
    std::ofstream(dir / "baselineModel.dae", std::ios::trunc) << "<COLLADA><library_controllers/></COLLADA>";
    expect_input_error([&] { load_bash_template(dir); }, dir / "baselineModel.dae", "no skin controller");
    std::ofstream(dir / "baselineModel.dae", std::ios::trunc) << "<COLLADA><unclosed>";
    EXPECT_THROW(load_bash_template(dir), InputError);
  }
  {
    const fs::path dir = linked_model_dir("bash-open-mesh", {"fix_mesh.obj"});
    std::string text;
    {
      std::ifstream in(dir / "fix_mesh.obj");
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const auto last_face = text.rfind("\nf ");
    ASSERT_NE(last_face, std::string::npos);
    text.resize(last_face + 1);  // drop the last triangle
    std::ofstream(dir / "fix_mesh.obj", std::ios::trunc) << text;
    expect_input_error([&] { load_bash_template(dir); }, dir / "fix_mesh.obj", "not a closed");
  }
  {
    const fs::path dir = linked_model_dir("bash-bad-markers", {"markers.obj"});
    std::ofstream(dir / "markers.obj", std::ios::app) << "o Extra\nv 0 0 0\nv 1 1 1\n";
    expect_input_error([&] { load_bash_template(dir); }, dir / "markers.obj", "\"Extra\" has 2 vertices");
  }
}

}  // namespace
}  // namespace osimskin::body
