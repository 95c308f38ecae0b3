#include "osimskin/osim/bone_meshes.hpp"

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/motion.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

TEST(BoneMeshes, Gait2392BonesLoadAndSitOnTheirBodies) {
  const auto file = test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim");
  const Model model = read_model(file);
  const BoneMeshes bones = load_bone_meshes(model, file.parent_path(), {}, test::data_dir());
  EXPECT_TRUE(bones.missing.empty()) << bones.missing.front();
  ASSERT_GE(bones.meshes.size(), 20u);
  // Posed at the default coordinates, the femur meshes span the thighs: their top near the hip
  // joint centre and about a femur length (~0.4 m) tall; the skull is the highest bone.
  const auto x = body_transforms(model, default_coordinates(model));
  double highest = -1e9;
  std::string top;
  for (const BoneMesh& b : bones.meshes) {
    ASSERT_GT(b.mesh.triangles.rows(), 0) << b.mesh_file;
    Eigen::AlignedBox3d box;
    for (Eigen::Index v = 0; v < b.mesh.vertices.rows(); ++v)
      box.extend(x[b.body].apply(b.mesh.vertices.row(v).transpose()));
    if (box.max().y() > highest) {
      highest = box.max().y();
      top = b.mesh_file;
    }
    if (b.mesh_file == "femur_r.vtp") {
      // From the trochanter (above the hip centre, the femur's origin) to the condyles (at the
      // knee, the tibia's origin).
      int tibia = 0;
      while (model.bodies[static_cast<std::size_t>(tibia)].name != "tibia_r") ++tibia;
      EXPECT_NEAR(box.max().y(), x[b.body].translation.y(), 0.08);
      EXPECT_NEAR(box.min().y(), x[static_cast<std::size_t>(tibia)].translation.y(), 0.06);
    }
  }
  EXPECT_NE(top.find("skull"), std::string::npos) << top;
}

// OpenCap's Lai-Arnold model hides the blocks of its phantom scapula bodies
// (<Appearance><visible>false</visible>): the reader marks exactly those two invisible and
// the bone meshes, which the fit, contact and the renderer use, leave them out.
TEST(BoneMeshes, GeometryTheModelHidesIsNotLoaded) {
  const auto file =
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim");
  const Model model = read_model(file);
  std::vector<std::string> hidden;
  std::size_t visible = 0;
  for (const auto& body : model.bodies) {
    for (const auto& g : body.geometry) {
      if (g.visible) {
        ++visible;
      } else {
        hidden.push_back(body.name + ":" + g.mesh_file);
      }
    }
  }
  EXPECT_EQ(hidden, (std::vector<std::string>{"scapulaPhantom_r:block.vtp", "scapulaPhantom_l:block.vtp"}));
  EXPECT_GT(visible, 70u);
  const BoneMeshes bones = load_bone_meshes(model, file.parent_path(), {}, test::data_dir());
  EXPECT_EQ(bones.hidden, 2u);
  EXPECT_EQ(bones.meshes.size() + bones.missing.size(), visible);
  for (const BoneMesh& b : bones.meshes) {
    EXPECT_NE(b.mesh_file, "block.vtp");
    EXPECT_EQ(model.bodies[static_cast<std::size_t>(b.body)].name.find("scapulaPhantom"), std::string::npos)
        << b.mesh_file;
  }
  for (const auto& m : bones.missing) EXPECT_NE(m, "block.vtp");
}

// 3.x files hide a DisplayGeometry with display_preference 0, which OpenSim 4 turns into
// visible = false (the Moco walk's tali).
TEST(BoneMeshes, A3xDisplayPreferenceOfZeroHidesTheMesh) {
  const Model model = read_model(test::data("opensim-core/OpenSim/Moco/Test/subject_walk_armless_18musc.osim"));
  std::vector<std::string> hidden;
  for (const auto& body : model.bodies) {
    for (const auto& g : body.geometry) {
      if (!g.visible) hidden.push_back(g.mesh_file);
    }
  }
  EXPECT_EQ(hidden, (std::vector<std::string>{"r_talus.vtp", "l_talus.vtp"}));
}

TEST(SampleMotion, InterpolatesLinearlyAndHoldsTheEnds) {
  const auto file = test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim");
  const Model model = read_model(file);
  const Motion motion =
      read_motion(model, test::data("opensim-models/Tutorials/Intro_to_Musculoskeletal_Modeling/normal.mot"));
  ASSERT_GT(motion.frames(), 3u);
  std::vector<double> q(model.dof());
  const double t0 = motion.time[1], t1 = motion.time[2];
  sample_motion(motion, 0.25 * t0 + 0.75 * t1, q);
  for (std::size_t c = 0; c < model.dof(); ++c) {
    EXPECT_NEAR(q[c], 0.25 * motion.frame(1)[c] + 0.75 * motion.frame(2)[c], 1e-12) << c;
  }
  sample_motion(motion, motion.time.front() - 1.0, q);
  EXPECT_EQ(q[3], motion.frame(0)[3]);
  sample_motion(motion, motion.time.back() + 1.0, q);
  EXPECT_EQ(q[3], motion.frame(motion.frames() - 1)[3]);
}

TEST(FrameTimes, StepsBySpeedOverFpsAndKeepsTheEnd) {
  const auto t = frame_times(0.5, 1.5, 30.0);
  ASSERT_EQ(t.size(), 31u);
  EXPECT_DOUBLE_EQ(t.back(), 1.5);
  EXPECT_EQ(frame_times(0.0, 1.0, 10.0, 0.5).size(), 21u);  // half speed: 0.05 s of motion per frame
  EXPECT_THROW(frame_times(0.0, 1.0, 0.0), InputError);
  EXPECT_THROW(frame_times(0.0, 1.0, 30.0, -1.0), InputError);
}

}  // namespace
}  // namespace osimskin::osim
