// The template fit: body mapping on every model with legs, eq. 1 scaling on a hand-made chain,
// the shape fit, and whole fits against the issue's aims (joint centres within 2 cm, marker RMSE
// at most 1 cm and maximum at most 2.5 cm, markers between 1 cm inside and 2.5 cm outside).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "osimskin/body/makehuman.hpp"
#include "osimskin/core/error.hpp"
#include "osimskin/fit/body_map.hpp"
#include "osimskin/fit/fit.hpp"
#include "osimskin/fit/fit_file.hpp"
#include "osimskin/fit/internal_markers.hpp"
#include "osimskin/fit/segment_scaling.hpp"
#include "osimskin/geometry/inside_mesh.hpp"
#include "osimskin/geometry/self_intersection.hpp"
#include "osimskin/geometry/surface_distance.hpp"
#include "osimskin/osim/bone_meshes.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "support/test_data.hpp"

namespace osimskin::fit {
namespace {

FitOptions options(const std::string& tmpl = "makehuman") {
  FitOptions o;
  o.template_name = tmpl;
  o.data_dir = test::data_dir();
  o.cache_dir = std::filesystem::temp_directory_path() / "osimskin-tests-cache";
  return o;
}

const body::BodyTemplate& makehuman() {
  static const body::BodyTemplate t = load_template(options());
  return t;
}

TEST(FitBodyMap, EveryModelWithLegsMapsItsLegsAndTrunk) {
  std::size_t mapped = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::data_dir())) {
    if (e.path().extension() != ".osim") continue;
    osim::Model m;
    try {
      m = osim::read_model(e.path());
    } catch (const InputError&) {
      continue;
    }
    if (m.body_index("femur_r") < 0 && m.body_index("femur_l") < 0) continue;
    const BodyMap map = map_bodies(m, makehuman());
    ++mapped;
    const auto& t = makehuman();
    for (std::size_t i = 0; i < t.bones.size(); ++i)
      ASSERT_GT(map.body_of_bone[i], 0) << e.path() << " " << t.bones[i].name;
    auto body_of = [&](const char* bone) { return m.bodies[map.body_of_bone[body::bone_index(t, bone)]].name; };
    if (m.body_index("femur_r") >= 0) {
      EXPECT_EQ(body_of("upperleg01.R"), "femur_r") << e.path();
      EXPECT_EQ(body_of("lowerleg01.R"), m.body_index("tibia_r") >= 0 ? "tibia_r" : "femur_r") << e.path();
    }
    if (m.body_index("femur_l") >= 0) {
      EXPECT_EQ(body_of("upperleg02.L"), "femur_l") << e.path();
    }
    if (m.body_index("calcn_r") >= 0) {
      EXPECT_EQ(body_of("foot.R"), "calcn_r") << e.path();
    }
    // No left-leg bone on a right-side body, and the reverse.
    for (std::size_t i = 0; i < t.bones.size(); ++i) {
      const std::string& bone = t.bones[i].name;
      const std::string& body = m.bodies[map.body_of_bone[i]].name;
      if (bone.find("leg") != std::string::npos && bone.size() > 2 && bone.substr(bone.size() - 2) == ".L") {
        EXPECT_EQ(body.find("_r"), std::string::npos) << e.path() << ": " << bone << " -> " << body;
      }
    }
    // Models without arms carry the arms on the trunk; with arms, on the humerus.
    const std::string arm = body_of("upperarm01.R");
    if (m.body_index("humerus_r") >= 0) {
      EXPECT_EQ(arm, "humerus_r") << e.path();
    } else if (m.body_index("torso") >= 0) {
      EXPECT_EQ(arm, "torso") << e.path();
    } else {
      EXPECT_EQ(arm, "pelvis") << e.path();  // leg-only models carry everything above on the pelvis
    }
    // Talus and patella get no skin of their own.
    for (const char* b : {"talus_r", "patella_r"}) {
      const int bi = m.body_index(b);
      if (bi >= 0) {
        EXPECT_TRUE(map.bones_of_body[bi].empty()) << e.path() << " " << b;
      }
    }
  }
  EXPECT_GE(mapped, 20u);
}

TEST(FitBodyMap, AModelWithoutPelvisOrTrunkIsRefused) {
  const osim::Model arm = osim::read_model(test::data("opensim-models/Models/Arm26/arm26.osim"));
  try {
    map_bodies(arm, makehuman());
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no body maps to a pelvis or a trunk"), std::string::npos) << e.what();
  }
}

// Eq. 1 on a hand-made chain: a straight "leg" of three bodies with template segments of 0.4 m
// and model segments of 0.5 m and 0.3 m: the scaled template's joints land on the model's and
// the shank's scale is its own, not the thigh's times its own.
TEST(FitScaling, EquationOneScalesEachSegmentAboutItsOwnJointWithoutInheriting) {
  const std::string xml =
      "<OpenSimDocument Version=\"40000\"><Model name=\"chain\"><Ground name=\"ground\"/><BodySet><objects>"
      "<Body name=\"pelvis\"><mass>1</mass></Body><Body name=\"femur_r\"><mass>1</mass></Body>"
      "<Body name=\"tibia_r\"><mass>1</mass></Body><Body name=\"calcn_r\"><mass>1</mass></Body></objects></BodySet><JointSet><objects>"
      "<WeldJoint name=\"g\"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/pelvis</socket_child_frame></WeldJoint>"
      "<WeldJoint name=\"hip_r\"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame><socket_child_frame>/bodyset/femur_r</socket_child_frame></WeldJoint>"
      "<WeldJoint name=\"knee_r\"><socket_parent_frame>k</socket_parent_frame><socket_child_frame>/bodyset/tibia_r</socket_child_frame>"
      "<frames><PhysicalOffsetFrame name=\"k\"><socket_parent>/bodyset/femur_r</socket_parent><translation>0 -0.5 0</translation></PhysicalOffsetFrame></frames></WeldJoint>"
      "<WeldJoint name=\"ankle_r\"><socket_parent_frame>a</socket_parent_frame><socket_child_frame>/bodyset/calcn_r</socket_child_frame>"
      "<frames><PhysicalOffsetFrame name=\"a\"><socket_parent>/bodyset/tibia_r</socket_parent><translation>0 -0.3 0</translation></PhysicalOffsetFrame></frames></WeldJoint>"
      "</objects></JointSet></Model></OpenSimDocument>";
  const osim::Model m = osim::parse_model(xml, "chain.osim");
  std::vector<JointCorrespondence> cs(3);
  const char* names[3] = {"hip_r", "knee_r", "ankle_r"};
  for (int i = 0; i < 3; ++i) {
    cs[i].name = names[i];
    cs[i].joint = m.joint_index(names[i]);
    cs[i].body = m.joints[cs[i].joint].child_body;
    cs[i].body_point = Eigen::Vector3d::Zero();
    cs[i].template_point = Eigen::Vector3d(0, -0.4 * i, 0);
  }
  const SegmentScaling s = compute_segment_scaling(m, cs, osim::default_coordinates(m));
  const int femur = m.body_index("femur_r"), tibia = m.body_index("tibia_r"), calcn = m.body_index("calcn_r");
  EXPECT_NEAR(s.scale[femur], 0.5 / 0.4, 1e-12);
  EXPECT_NEAR(s.scale[tibia], 0.3 / 0.4, 1e-12);       // not 1.25 * 0.75: not inherited
  EXPECT_NEAR(s.scale[calcn], s.scale[tibia], 1e-12);  // nothing below: the parent's
  // The joints land on the model's: knee at -0.5, ankle at -0.8.
  EXPECT_TRUE(s.apply(femur, cs[1].template_point).isApprox(Eigen::Vector3d(0, -0.5, 0)));
  EXPECT_TRUE(s.apply(tibia, cs[1].template_point).isApprox(Eigen::Vector3d(0, -0.5, 0)));  // continuous at the knee
  EXPECT_TRUE(s.apply(tibia, cs[2].template_point).isApprox(Eigen::Vector3d(0, -0.8, 0)));
  // A point half way down the template shank lands half way down the model's.
  EXPECT_TRUE(s.apply(tibia, Eigen::Vector3d(0, -0.6, 0)).isApprox(Eigen::Vector3d(0, -0.65, 0)));
}

TEST(FitSurface, SignedDistanceOfACube) {
  MatrixX3dR v(8, 3);
  v << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  MatrixX3iR f(12, 3);
  f << 0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7;
  EXPECT_NEAR(geometry::winding_number(v, f, Eigen::Vector3d(0.5, 0.5, 0.5)), 1.0, 1e-9);
  EXPECT_NEAR(geometry::winding_number(v, f, Eigen::Vector3d(2, 0.5, 0.5)), 0.0, 1e-9);
  EXPECT_NEAR(geometry::signed_distance(v, f, Eigen::Vector3d(0.5, 0.5, 0.25)), -0.25, 1e-12);
  EXPECT_NEAR(geometry::signed_distance(v, f, Eigen::Vector3d(0.5, 0.5, 1.5)), 0.5, 1e-12);
  EXPECT_NEAR(geometry::signed_distance(v, f, Eigen::Vector3d(2, 2, 0.5)), std::sqrt(2.0), 1e-12);
}

// The share of the trunk's and head's bone-mesh vertices (the model's hat_* meshes: spine, ribs,
// skull, jaw) inside the fitted rest skin, the bones posed at the fit's q0; per mesh in `per_mesh`.
double torso_containment(const osim::Model& model, const std::filesystem::path& model_file, const FitResult& r,
                         std::string* per_mesh) {
  const osim::BoneMeshes bones = osim::load_bone_meshes(model, model_file.parent_path(), {}, test::data_dir());
  const geometry::InsideMeshTester tester(r.body.rest_vertices, r.body.triangles);
  std::size_t inside = 0, total = 0;
  for (const auto& b : bones.meshes) {
    if (b.mesh_file.find("hat_") == std::string::npos || b.body <= 0) continue;
    const RigidTransform& x = r.body.bind[static_cast<std::size_t>(b.body)];
    MatrixX3dR p(b.mesh.vertices.rows(), 3);
    for (Eigen::Index v = 0; v < p.rows(); ++v) p.row(v) = x.apply(b.mesh.vertices.row(v).transpose()).transpose();
    const std::size_t n = tester.count_inside(p);
    inside += n;
    total += static_cast<std::size_t>(p.rows());
    if (per_mesh)
      *per_mesh +=
          fmt::format(" {} {:.1f}%", b.mesh_file, 100.0 * static_cast<double>(n) / std::max<Eigen::Index>(1, p.rows()));
  }
  return total ? static_cast<double>(inside) / static_cast<double>(total) : 1.0;
}

struct FitCase {
  const char* name;
  const char* model;
  const char* tmpl;
  bool arms;
};

class FitModels : public ::testing::TestWithParam<FitCase> {};

TEST_P(FitModels, MeetsTheAims) {
  const FitCase& c = GetParam();
  const osim::Model model = osim::read_model(test::data(c.model));
  const FitResult r = fit_body(model, options(c.tmpl));
  const auto& rep = r.report;
  std::cout << c.name << ": markers rmse " << rep["markers"]["rmse_m"] << " max " << rep["markers"]["max_m"] << " skin "
            << rep["markers"]["skin_distance_min_m"] << " .. " << rep["markers"]["skin_distance_max_m"] << " height "
            << rep["height_m"] << " skeleton " << rep["skeleton_height_m"] << " seconds " << rep["seconds"]
            << " reposed " << rep["reposed_segments"] << " xyz " << rep["scales_xyz"].dump() << "\n";
  std::size_t checked = 0;
  for (const auto& j : rep["joint_centers"]) {
    const std::string n = j["name"];
    std::cout << "  " << n << " " << j["distance_m"] << "\n";
    const bool leg = n.rfind("hip", 0) == 0 || n.rfind("knee", 0) == 0 || n.rfind("ankle", 0) == 0;
    const bool arm = n.rfind("shoulder", 0) == 0 || n.rfind("elbow", 0) == 0 || n.rfind("wrist", 0) == 0;
    if (leg || (arm && c.arms)) {
      EXPECT_LE(j["distance_m"].get<double>(), 0.02) << c.name << " " << n;
      ++checked;
    }
  }
  EXPECT_GE(checked, c.arms ? 12u : 6u);
  if (!model.markers.empty()) {
    // The issue's aims: RMSE <= 1 cm, max <= 2.5 cm, every marker between 1 cm inside and 2.5 cm
    // outside the skin. Met since the skin is refined onto the markers and over the bones
    // (skin_refinement.hpp): 6.1-9.0 mm RMSE, max 11-14.4 mm, skin distances -2.9 .. +14.4 mm
    // (before: 12.5-18 mm RMSE, max 26-40 mm, -30 .. +40 mm). How far that generalises to markers
    // the refinement does not see is FitRefinement.HeldOutMarkersComeCloser's business.
    EXPECT_LE(rep["markers"]["rmse_m"].get<double>(), 0.010) << c.name;
    EXPECT_LE(rep["markers"]["max_m"].get<double>(), 0.025) << c.name;
    EXPECT_GE(rep["markers"]["skin_distance_min_m"].get<double>(), -0.010) << c.name;
    EXPECT_LE(rep["markers"]["skin_distance_max_m"].get<double>(), 0.025) << c.name;
  }
  // The bind pose stands upright: before the trunk was stretched to the model's hips-to-shoulders
  // height (trunk_height.hpp), pose matching tilted the Hamner and Rajagopal pelvis 30 degrees
  // forward and bent the lumbar joint 45 degrees back to reach the shoulders. Upright here means
  // within 16 degrees (we measure 4-15 degrees, Rajagopal's pelvis the most since the hip joints
  // are placed at the model's width; the template stands with its hips slightly flexed).
  for (std::size_t k = 0; k < model.coordinates.size(); ++k) {
    const std::string& n = model.coordinates[k].name;
    if (n == "pelvis_tilt" || n == "pelvis_list" || n.rfind("lumbar_", 0) == 0) {
      EXPECT_LE(std::abs(r.body.q0[static_cast<Eigen::Index>(k)]), 16.0 * 3.14159265358979 / 180.0)
          << c.name << " " << n;
    }
  }
  // The soles lie under the foot bones (fit_part_to_bones on each foot): before the feet were
  // fitted to their bones, the Hamner and Rajagopal calcanei came 8-12 mm through the skin's sole
  // (the models in Models/), the registered Hamner's 36 mm.
  {
    const osim::BoneMeshes bones =
        osim::load_bone_meshes(model, test::data(c.model).parent_path(), {}, test::data_dir());
    for (const char* side : {"_r", "_l"}) {
      double bone_low = 1e300, skin_low = 1e300;
      for (const auto& b : bones.meshes) {
        const std::string& n = model.bodies[static_cast<std::size_t>(b.body)].name;
        if (n != std::string("calcn") + side && n != std::string("toes") + side) continue;
        for (Eigen::Index v = 0; v < b.mesh.vertices.rows(); ++v)
          bone_low = std::min(
              bone_low, r.body.bind[static_cast<std::size_t>(b.body)].apply(b.mesh.vertices.row(v).transpose()).y());
      }
      if (bone_low > 1e299) continue;
      for (Eigen::Index v = 0; v < r.body.rest_vertices.rows(); ++v) {
        const int b = r.body.weight_bodies(v, 0);
        if (b <= 0) continue;
        const std::string& n = model.bodies[static_cast<std::size_t>(b)].name;
        if (n == std::string("calcn") + side || n == std::string("toes") + side || n == std::string("talus") + side)
          skin_low = std::min(skin_low, r.body.rest_vertices(v, 1));
      }
      std::cout << "  sole " << side << " skin below bones by " << 1e3 * (bone_low - skin_low) << " mm\n";
      // Within 3 mm (the heel pad is soft), except the registered Hamner model, whose scaled
      // feet the correction's bounded scale cannot cover: 36-37 mm through before, 20-27 mm now.
      const bool registered_hamner = std::string(c.name).rfind("hamner", 0) == 0;
      EXPECT_LT(skin_low, bone_low + (registered_hamner ? 0.03 : 0.003))
          << c.name << side << ": the foot bones come through the sole";
    }
  }
  {
    std::string per_mesh;
    const double contained = torso_containment(model, test::data(c.model), r, &per_mesh);
    std::cout << "  torso bone containment " << contained << ":" << per_mesh << "\n";
    // The trunk's and head's bones under the skin (bone_containment.hpp): before the bone
    // objective 5-50 % of their vertices lay inside the MakeHuman skin; now 62-73 %.
    EXPECT_GE(contained, std::string(c.tmpl) == "bash" ? 0.8 : 0.6) << c.name << ":" << per_mesh;
  }
  // The template's height against the skeleton's bone meshes, within 10 cm (the paper: 6.7 +- 4.8 cm
  // off; we measure 0.3-8 cm).
  if (rep["skeleton_height_m"].is_number()) {
    EXPECT_NEAR(rep["height_m"].get<double>(), rep["skeleton_height_m"].get<double>(), 0.10) << c.name;
  }
  // The fitted body is whole: weights sum to 1, bind transforms per body.
  EXPECT_EQ(r.body.bind.size(), model.bodies.size());
  for (Eigen::Index v = 0; v < r.body.weight_values.rows(); ++v) {
    ASSERT_NEAR(r.body.weight_values.row(v).sum(), 1.0f, 1e-5f);
  }
  // And round-trips through a fit file.
  const auto file = test::scratch_dir(std::string("fit-") + c.name) / "body.fit";
  write_fit(file, r.body, rep);
  const FittedBody back = read_fit(file);
  EXPECT_EQ(back.rest_vertices, r.body.rest_vertices);
  EXPECT_EQ(back.weight_bodies, r.body.weight_bodies);
  EXPECT_EQ(back.q0, r.body.q0);
  check_fit_matches_model(back, model, file);
}

INSTANTIATE_TEST_SUITE_P(
    Models, FitModels,
    ::testing::Values(
        FitCase{"gait2392",
                "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_simbody_adjusted_StaticOp.osim",
                "makehuman", false},
        FitCase{"gait2354", "opensim-models/Pipelines/Gait2354_Simbody/OutputReference/subject01_simbody.osim",
                "makehuman", false},
        FitCase{"gait10dof18musc", "opensim-models/Models/Gait10dof18musc/gait10dof18musc.osim", "makehuman", false},
        FitCase{"rajagopal2016", "opensim-models/Models/Rajagopal/Rajagopal2016.osim", "makehuman", true},
        FitCase{"hamner", "opensim-models/Pipelines/Hamner/outputReference/subject02_registered.osim", "makehuman",
                true},
        FitCase{"hamner_bash", "opensim-models/Pipelines/Hamner/outputReference/subject02_registered.osim", "bash",
                true}),
    [](const ::testing::TestParamInfo<FitCase>& p) { return std::string(p.param.name); });

TEST(Fit, ShapeFitReducesSegmentLengthError) {
  const osim::Model model = osim::read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  const FitResult r = fit_body(model, options());
  const auto& s = r.report["shape"];
  EXPECT_LT(s["segment_length_rms_after_m"].get<double>(), s["segment_length_rms_before_m"].get<double>());
}

TEST(Fit, MissingTemplateFilesAreAClearError) {
  FitOptions o = options();
  o.data_dir = test::scratch_dir("fit-no-template");
  o.cache_dir = test::scratch_dir("fit-no-template-cache");
  const osim::Model model = osim::read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  EXPECT_THROW(fit_body(model, o), InputError);
  o.template_name = "bash";
  EXPECT_THROW(fit_body(model, o), InputError);
}

// Fit files: fit_file_test.cpp.

// Markers at joint centres are not on the skin (internal_markers.hpp): the Hamner model's
// virtual RHJC, RKJC, RSJC, REJC, RWJC and RAJC (and their left twins) are found, by name and by
// lying on a joint centre, and no skin marker is taken for one.
TEST(FitMarkers, JointCentreMarkersAreNotSkinMarkers) {
  EXPECT_TRUE(joint_centre_marker_name("RHJC"));
  EXPECT_TRUE(joint_centre_marker_name("L_KJC"));
  EXPECT_TRUE(joint_centre_marker_name("hjc_r"));
  EXPECT_TRUE(joint_centre_marker_name("R.SJC"));
  EXPECT_TRUE(joint_centre_marker_name("LeftHipJointCenter"));
  EXPECT_FALSE(joint_centre_marker_name("R.Heel"));
  EXPECT_FALSE(joint_centre_marker_name("RJCAL"));  // "jc" followed by a letter
  EXPECT_FALSE(joint_centre_marker_name("Sternum"));

  const osim::Model hamner =
      osim::read_model(test::data("opensim-models/Models/Hamner/FullBodyModel_Hamner2010_v2_0.osim"));
  const auto reasons = internal_marker_reasons(hamner);
  std::set<std::string> internal;
  for (std::size_t i = 0; i < reasons.size(); ++i) {
    if (!reasons[i].empty()) internal.insert(hamner.markers[i].name);
  }
  const std::set<std::string> expected = {"RHJC", "LHJC", "RKJC", "LKJC", "RAJC", "LAJC",
                                          "RSJC", "LSJC", "REJC", "LEJC", "RWJC", "LWJC"};
  EXPECT_EQ(internal, expected);

  // Rajagopal: the joint-centre markers and the tibial plateaus (1.35 cm from the knee centre).
  const osim::Model raj = osim::read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  const auto rr = internal_marker_reasons(raj);
  std::set<std::string> raj_internal;
  for (std::size_t i = 0; i < rr.size(); ++i) {
    if (!rr[i].empty()) raj_internal.insert(raj.markers[i].name);
  }
  EXPECT_TRUE(raj_internal.count("R_tibial_plateau")) << "the tibial plateau lies on the knee centre";
  EXPECT_FALSE(raj_internal.count("RCAL")) << "the heel marker is a skin marker";
  EXPECT_FALSE(raj_internal.count("RLEL")) << "the lateral epicondyle marker is a skin marker";

  // A model whose markers are all on the skin keeps them all.
  const osim::Model gait = osim::read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  for (const auto& why : internal_marker_reasons(gait)) EXPECT_TRUE(why.empty()) << why;
}

// The trunk stretch of trunk_height.hpp on the Rajagopal model: the fitted template's hips-to-
// shoulders distance equals the model's (to 2 mm: the joints are then moved by the pose
// matching's repose step only), while the legs keep their length.
TEST(FitTrunk, HipsToShouldersMatchTheModel) {
  const osim::Model model = osim::read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  const FitResult r = fit_body(model, options());
  ASSERT_TRUE(r.trunk_stretch.applied);
  EXPECT_GT(r.trunk_stretch.ratio, 1.05) << "the MakeHuman trunk is shorter than Rajagopal's";
  Eigen::Vector3d hips = Eigen::Vector3d::Zero(), shoulders = Eigen::Vector3d::Zero();
  for (const auto& c : r.correspondences) {
    if (c.name.rfind("hip_", 0) == 0) hips += 0.5 * c.template_point;
    if (c.name.rfind("shoulder_", 0) == 0) shoulders += 0.5 * c.template_point;
  }
  EXPECT_NEAR((shoulders - hips).norm(), r.trunk_stretch.model_length, 0.002);
}

// The hip joints moved to the model's width (hip_joints.hpp) instead of the pelvis squeezed to it:
// the template's thighs no longer press into each other at the bind pose. gait2392: 99
// intersecting triangle pairs among the thighs' and pelvis's triangles with the squeezed pelvis,
// none with the hips placed, and none once the skin is refined: the refinement pushed the
// buttocks' cleft out over the sacrum until its two sides touched (8 pairs), and now fades its
// displacement where it makes such pairs (skin_refinement.hpp).
TEST(FitHips, ThighsStayApartAtTheBindPose) {
  const osim::Model model = osim::read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  auto thigh_pairs = [&](const FitResult& r) {
    std::vector<std::pair<int, int>> pairs;
    geometry::count_self_intersections(r.body.rest_vertices, r.body.triangles, &pairs);
    auto is_thigh_or_pelvis = [&](int f) {
      const std::string& n =
          model.bodies[static_cast<std::size_t>(r.body.weight_bodies(r.body.triangles(f, 0), 0))].name;
      return n == "femur_r" || n == "femur_l" || n == "pelvis";
    };
    std::size_t n = 0;
    for (const auto& [f, g] : pairs) n += is_thigh_or_pelvis(f) && is_thigh_or_pelvis(g);
    return n;
  };
  FitOptions squeezed = options();
  squeezed.place_hips = false;
  squeezed.refine_skin = false;
  const FitResult before = fit_body(model, squeezed);
  const FitResult r = fit_body(model, options());
  ASSERT_TRUE(r.hip_placement.applied);
  EXPECT_GT(r.hip_placement.moved, 0.005) << "MakeHuman's hips are wider than the model's";
  std::cout << "thigh and pelvis pairs: squeezed " << thigh_pairs(before) << ", hips placed " << thigh_pairs(r) << "\n";
  EXPECT_GE(thigh_pairs(before), 20u) << "the squeezed pelvis pressed the thighs together";
  EXPECT_EQ(thigh_pairs(r), 0u);
  // The pelvis keeps its shape: scaled alike on every axis.
  if (r.report["scales_xyz"].contains("pelvis")) {
    const auto& xyz = r.report["scales_xyz"]["pelvis"];
    EXPECT_NEAR(xyz[2].get<double>(), xyz[1].get<double>(), 0.02);
  }
}

// The refinement's displacement may make the skin pass through itself where two of its sheets lie
// close (the buttocks' cleft over the sacrum): measured 8-15 pairs on these models, every one
// faded out again, while at least 99 % of the bone samples stay inside (99.2-99.9 % measured);
// the template itself, posed, brings the chin into the front of the neck (6-10 pairs), drawn apart.
TEST(FitRefinement, MakesNoSelfIntersections) {
  std::size_t made = 0;
  for (const char* file : {"opensim-models/Models/Gait2392_Simbody/subject01.osim",
                           "opensim-models/Models/Hamner/FullBodyModel_Hamner2010_v2_0.osim",
                           "opensim-models/Models/Rajagopal/Rajagopal2016.osim"}) {
    const osim::Model model = osim::read_model(test::data(file));
    const FitResult r = fit_body(model, options());
    const auto& s = r.report["skin_refinement"];
    std::cout << file << ": pairs made " << s["intersecting_pairs_made"] << ", left " << s["intersecting_pairs_left"]
              << ", bone samples inside " << s["bones_inside_after"] << "\n";
    EXPECT_EQ(s["intersecting_pairs_left"].get<std::size_t>(), 0u) << file;
    EXPECT_EQ(s["crossing_pairs_left"].get<std::size_t>(), 0u) << file;
    EXPECT_GE(s["bones_inside_after"].get<double>(), 0.99) << file;
    made += s["intersecting_pairs_made"].get<std::size_t>() + s["crossing_pairs_drawn_apart"].get<std::size_t>();
    // The whole bind-pose skin: no crossing pair but between the digits of one hand or foot.
    std::vector<std::pair<int, int>> pairs;
    geometry::count_self_intersections(r.body.rest_vertices, r.body.triangles, &pairs);
    const std::vector<int> region = dominant_body(r.body);
    auto group = [&](int f) {
      const std::string& n =
          model.bodies[static_cast<std::size_t>(region[static_cast<std::size_t>(r.body.triangles(f, 0))])].name;
      if (n.find("hand") != std::string::npos) return std::string("hands");
      for (const char* foot : {"calcn", "toes", "talus"}) {
        if (n.find(foot) != std::string::npos) return std::string("foot") + n.back();
      }
      return std::string();
    };
    std::size_t crossing = 0;
    for (const auto& [f, g] : pairs) crossing += group(f).empty() || group(f) != group(g);
    EXPECT_EQ(crossing, 0u) << file;
  }
  EXPECT_GT(made, 0u) << "the case the untangling is for";
}

// The refinement fits the skin to the markers it is given; the honest measure is where markers it
// is not given end up. Rajagopal, 5 folds: held out, the markers lie closer to the refined skin
// than to the unrefined one (11.4 mm RMS against 13.7 mm measured), and the bones end inside.
TEST(FitRefinement, HeldOutMarkersComeCloser) {
  const osim::Model model = osim::read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  FitOptions plain = options();
  plain.refine_skin = false;
  const FitResult unrefined = fit_body(model, plain);
  FitOptions o = options();
  o.holdout_folds = 5;
  const FitResult r = fit_body(model, o);
  const auto& sr = r.report["skin_refinement"];
  const double before = unrefined.report["markers"]["rmse_m"].get<double>();
  const double held_out = sr["holdout"]["rmse_m"].get<double>();
  std::cout << "unrefined RMSE " << before << ", held-out RMS skin distance " << held_out << ", refined RMSE "
            << r.report["markers"]["rmse_m"] << "\n";
  EXPECT_LT(held_out, before);
  EXPECT_GE(sr["bones_inside_after"].get<double>(), 0.995);
  EXPECT_LT(sr["bones_inside_before"].get<double>(), 0.9);
  EXPECT_LT(sr["max_displacement_m"].get<double>(), 0.06) << "a refinement, not a new shape";
}

}  // namespace
}  // namespace osimskin::fit

namespace osimskin::fit {
namespace {

// Cached fits are keyed by the build's hash of the fit's sources (cmake/hash_sources.cmake): a
// SHA-256 in hex, the same on every call (before, the compile time of fit.cpp alone, which other
// fit sources' changes did not reach).
TEST(FitCache, KeyIsAHashOfTheSources) {
  const std::string stamp = fit_code_stamp();
  ASSERT_EQ(stamp.size(), 64u);
  EXPECT_EQ(stamp.find_first_not_of("0123456789abcdef"), std::string::npos) << stamp;
  EXPECT_EQ(stamp, std::string(fit_code_stamp()));
}

}  // namespace
}  // namespace osimskin::fit
