// The model reader on every .osim in the shared data, on both layouts, and on bad input.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

TEST(ModelReader, EveryModelInTheSharedDataLoadsOrIsRefusedClearly) {
  std::size_t loaded = 0, refused = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(test::data_dir())) {
    if (entry.path().extension() != ".osim") continue;
    try {
      const Model m = read_model(entry.path());
      ++loaded;
      EXPECT_GE(m.bodies.size(), 2u) << entry.path();
      EXPECT_EQ(m.joints.size() + 1, m.bodies.size()) << entry.path();
      // Every body is reached, parents first.
      std::vector<bool> seen(m.bodies.size(), false);
      seen[0] = true;
      for (const auto& j : m.joints) {
        EXPECT_TRUE(seen[j.parent_body]) << entry.path() << " joint " << j.name;
        seen[j.child_body] = true;
      }
      // The default pose gives finite transforms.
      const auto x = body_transforms(m, default_coordinates(m));
      for (const auto& t : x) EXPECT_TRUE(t.translation.allFinite() && t.rotation.allFinite()) << entry.path();
    } catch (const InputError& e) {
      ++refused;
      EXPECT_FALSE(std::string(e.what()).empty());
      EXPECT_NE(std::string(e.what()).find(entry.path().filename().string()), std::string::npos) << e.what();
      std::cout << "refused: " << e.what() << '\n';
    }
  }
  EXPECT_GE(loaded, 30u);
  EXPECT_EQ(refused, 0u);
}

// OpenSim 4.x's Coordinate::MotionType, derived from the joint as CustomJoint does it: an axis
// that is a LinearFunction of slope +-1 decides rotational or translational; a coordinate that
// only drives splines, multipliers or scaled lines is coupled (and is never read or written in
// degrees). It decides units only: `angular` still says whether it turns a rotation axis.
TEST(ModelReader, MotionTypesFollowOpenSimsCustomJointRule) {
  const Model raj = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  const Coordinate& knee = raj.coordinates[static_cast<std::size_t>(raj.coordinate_index("knee_angle_r"))];
  const Coordinate& beta = raj.coordinates[static_cast<std::size_t>(raj.coordinate_index("knee_angle_r_beta"))];
  EXPECT_EQ(knee.motion_type, MotionType::rotational);  // rotation1 is 1*q, the rest splines
  EXPECT_EQ(beta.motion_type, MotionType::coupled);     // the patella: splines and a multiplier only
  EXPECT_TRUE(beta.angular);
  EXPECT_EQ(raj.coordinates[static_cast<std::size_t>(raj.coordinate_index("pelvis_tx"))].motion_type,
            MotionType::translational);
  // RRA's adjusted model wraps the pelvis translations in MultiplierFunctions: coupled for OpenSim,
  // still lengths.
  const Model rra = read_model(
      test::data("opensim-models/Pipelines/Gait2392_Simbody/OutputReference/subject01_simbody_adjusted.osim"));
  const Coordinate& tx = rra.coordinates[static_cast<std::size_t>(rra.coordinate_index("pelvis_tx"))];
  EXPECT_EQ(tx.motion_type, MotionType::coupled);
  EXPECT_FALSE(tx.angular);
  EXPECT_STREQ(motion_type_name(MotionType::coupled), "coupled");
  // Other joint types say it themselves.
  const Model gait = read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  for (const auto& c : gait.coordinates) {
    EXPECT_NE(c.motion_type, MotionType::coupled) << c.name;
    EXPECT_EQ(c.angular, c.motion_type == MotionType::rotational) << c.name;
  }
}

TEST(ModelReader, Gait2392In4xLayout) {
  const Model m = read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  EXPECT_TRUE(m.layout_4x);
  EXPECT_EQ(m.bodies.size(), 13u);  // ground + 12
  EXPECT_EQ(m.dof(), 23u);
  EXPECT_EQ(m.muscles.size(), 92u);
  const int knee = m.coordinate_index("knee_angle_r");
  ASSERT_GE(knee, 0);
  EXPECT_EQ(m.coordinates[knee].motion_type, MotionType::rotational);
  EXPECT_EQ(m.coordinates[m.coordinate_index("pelvis_tx")].motion_type, MotionType::translational);
  const auto& hip = m.joints[m.joint_index("hip_r")];
  EXPECT_EQ(m.bodies[hip.parent_body].name, "pelvis");
  EXPECT_EQ(m.bodies[hip.child_body].name, "femur_r");
  EXPECT_EQ(hip.type, JointType::custom);
  EXPECT_FALSE(m.bodies[m.body_index("femur_r")].geometry.empty());
  EXPECT_EQ(m.bodies[m.body_index("femur_r")].geometry[0].mesh_file, "femur_r.vtp");
  // Conditional and moving path points are recognised.
  const auto& semimem = m.muscles[m.muscle_index("semimem_r")];
  bool conditional = false;
  for (const auto& p : semimem.points) conditional |= p.kind == PathPointKind::conditional;
  EXPECT_TRUE(conditional);
  const auto& rf = m.muscles[m.muscle_index("rect_fem_r")];
  bool moving = false;
  for (const auto& p : rf.points) moving |= p.kind == PathPointKind::moving;
  EXPECT_TRUE(moving);
}

TEST(ModelReader, Gait2392In3xLayout) {
  const Model m = read_model(test::data("opensim-models/notebooks/resources/Tutorial 4/gait2392.osim"));
  EXPECT_FALSE(m.layout_4x);
  EXPECT_EQ(m.version, 30000);
  EXPECT_EQ(m.bodies.size(), 13u);
  EXPECT_EQ(m.dof(), 23u);
  EXPECT_EQ(m.muscles.size(), 92u);
  EXPECT_GT(m.markers.size(), 10u);
}

TEST(ModelReader, CouplersAndWrapObjectsAreRead) {
  const Model m = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  EXPECT_GE(m.couplers.size(), 2u);
  const int beta = m.coordinate_index("knee_angle_r_beta");
  ASSERT_GE(beta, 0);
  EXPECT_GE(m.coordinates[beta].coupler, 0);
  EXPECT_GT(m.wrap_objects.size(), 10u);
  Eigen::VectorXd q = default_coordinates(m);
  q[m.coordinate_index("knee_angle_r")] = -1.0;
  apply_couplers(m, q);
  EXPECT_NEAR(q[beta], -1.0, 1e-12);  // LinearFunction 1 0
}

// Constraints other than couplers are not enforced: each one OpenSim would enforce is named in
// a warning (the bouncing block's two PointOnLineConstraints), couplers are not.
TEST(ModelReader, ConstraintsThatAreNotEnforcedAreNamed) {
  const Model block = read_model(test::data("opensim-models/Models/BouncingBlock/bouncing_block.osim"));
  std::size_t named = 0;
  for (const auto& w : block.warnings) {
    if (w.find("not enforced") == std::string::npos) continue;
    EXPECT_NE(w.find("PointOnLineConstraint"), std::string::npos) << w;
    named += w.find("\"lock_block_to_y_axis\"") != std::string::npos ||
             w.find("\"lock_foot_to_y_axis\"") != std::string::npos;
  }
  EXPECT_EQ(named, 2u);
  const Model lai = read_model(
      test::data("field-models/opencap-processing/LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"));
  EXPECT_EQ(lai.couplers.size(), 2u);
  for (const auto& w : lai.warnings) EXPECT_EQ(w.find("not enforced"), std::string::npos) << w;
}

// A marker set file is read by position as OpenSim reads it: a misnamed element still gives its
// markers (with a warning naming it), another kind of document is refused naming the file.
TEST(ModelReader, MarkerSetFilesAreReadByPosition) {
  const auto dir = test::scratch_dir("marker_set_by_position");
  std::ofstream(dir / "markers.xml")
      << "<OpenSimDocument Version=\"40000\"><Markerset name=\"m\"><objects>"
         "<Marker name=\"NEW\"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame>"
         "<location>0.1 0.2 0.3</location></Marker></objects></Markerset></OpenSimDocument>";
  Model m = read_model(test::data("opensim-models/Models/Gait2392_Simbody/subject01.osim"));
  const std::size_t warnings = m.warnings.size();
  add_marker_set(m, dir / "markers.xml");
  const int added = m.marker_index("NEW");
  ASSERT_GE(added, 0);
  EXPECT_EQ(m.markers[static_cast<std::size_t>(added)].location, Eigen::Vector3d(0.1, 0.2, 0.3));
  ASSERT_EQ(m.warnings.size(), warnings + 1);
  EXPECT_NE(m.warnings.back().find("<Markerset>"), std::string::npos) << m.warnings.back();
  std::ofstream(dir / "tool.xml") << "<OpenSimDocument Version=\"40000\"><ScaleTool name=\"s\"/></OpenSimDocument>";
  try {
    add_marker_set(m, dir / "tool.xml");
    ADD_FAILURE() << "a ScaleTool was read as a marker set";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tool.xml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ScaleTool"), std::string::npos) << e.what();
  }
}

TEST(ModelReader, TwoPointOhEraFilesLoad) {
  const Model m = read_model(test::data("opensim-core/Applications/Scale/tests/resources/gait2354_simbody.osim"));
  EXPECT_EQ(m.version, 20302);
  EXPECT_FALSE(m.layout_4x);
  EXPECT_EQ(m.dof(), 23u);
}

std::string error_of(const std::string& xml) {
  try {
    parse_model(xml, "bad.osim");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelReader, BadInputNamesTheElement) {
  EXPECT_NE(error_of("<nope/>").find("expected an OpenSim model"), std::string::npos);
  EXPECT_NE(error_of("<OpenSimDocument><Model").find("bad.osim:1"), std::string::npos);
  const std::string ellipsoid =
      "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects><Body name=\"b\"><mass>1</mass></Body></objects></BodySet>"
      "<JointSet><objects><EllipsoidJoint name=\"e\"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame></EllipsoidJoint></objects></JointSet></Model></OpenSimDocument>";
  const std::string e = error_of(ellipsoid);
  EXPECT_NE(e.find("EllipsoidJoint is not supported"), std::string::npos) << e;
  EXPECT_NE(e.find("JointSet"), std::string::npos) << e;
  const std::string bad_socket =
      "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects><Body name=\"b\"><mass>1</mass></Body></objects></BodySet>"
      "<JointSet><objects><PinJoint name=\"p\"><socket_parent_frame>/nowhere</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>"
      "<coordinates><Coordinate name=\"q\"/></coordinates></PinJoint></objects></JointSet></Model></OpenSimDocument>";
  EXPECT_NE(error_of(bad_socket).find("/nowhere"), std::string::npos);
  const std::string bad_number =
      "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects><Body name=\"b\"><mass>heavy</mass></Body></objects></BodySet></Model></OpenSimDocument>";
  const std::string n = error_of(bad_number);
  EXPECT_NE(n.find("expected a number"), std::string::npos) << n;
  EXPECT_NE(n.find("Body[@name='b']/mass"), std::string::npos) << n;
  const std::string unconnected =
      "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects><Body name=\"b\"><mass>1</mass></Body></objects></BodySet></Model></OpenSimDocument>";
  EXPECT_NE(error_of(unconnected).find("not connected"), std::string::npos);
}

// Regression: a model that declares ISO-8859-1 and has an accented name was read as UTF-8, and
// `info --json`, the glTF and the page then exited 1 on invalid UTF-8.
TEST(ModelReader, TheDeclaredEncodingIsHonoured) {
  const auto model_named = [](const std::string& body) {
    return "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects><Body name=\"" +
           body +
           "\"><mass>1</mass></Body></objects></BodySet><JointSet><objects><PinJoint name=\"p\"><socket_parent_frame>/ground"
           "</socket_parent_frame><socket_child_frame>/bodyset/" +
           body +
           "</socket_child_frame><coordinates><Coordinate name=\"q\"/></coordinates></PinJoint></objects></JointSet></Model>"
           "</OpenSimDocument>";
  };
  const Model latin =
      parse_model("<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n" + model_named("F\xe9mur"), "latin1.osim");
  EXPECT_EQ(latin.bodies[1].name, "F\xc3\xa9mur");  // now UTF-8
  const Model utf8 =
      parse_model("<?xml version=\"1.0\" encoding='UTF-8'?>\n" + model_named("F\xc3\xa9mur"), "utf8.osim");
  EXPECT_EQ(utf8.bodies[1].name, "F\xc3\xa9mur");
  const std::string e = error_of("<?xml version=\"1.0\" encoding=\"Shift_JIS\"?>\n" + model_named("b"));
  EXPECT_NE(e.find("expected UTF-8 or ISO-8859-1"), std::string::npos) << e;
  EXPECT_NE(e.find("bad.osim:1"), std::string::npos) << e;
}

// Joints other than CustomJoint follow Simbody's mobilizers.
TEST(ModelReader, PinFreeAndPlanarJointsMoveAsSimbodyDefinesThem) {
  const std::string xml =
      "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><Ground name=\"ground\"/><BodySet><objects>"
      "<Body name=\"a\"><mass>1</mass></Body><Body name=\"b\"><mass>1</mass></Body><Body name=\"c\"><mass>1</mass></Body></objects></BodySet>"
      "<JointSet><objects>"
      "<FreeJoint name=\"f\"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/a</socket_child_frame>"
      "<coordinates><Coordinate name=\"rx\"/><Coordinate name=\"ry\"/><Coordinate name=\"rz\"/><Coordinate name=\"tx\"/><Coordinate name=\"ty\"/><Coordinate name=\"tz\"/></coordinates></FreeJoint>"
      "<PinJoint name=\"p\"><socket_parent_frame>a_off</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame>"
      "<coordinates><Coordinate name=\"q\"/></coordinates>"
      "<frames><PhysicalOffsetFrame name=\"a_off\"><socket_parent>/bodyset/a</socket_parent><translation>0 1 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame></frames></PinJoint>"
      "<PlanarJoint name=\"pl\"><socket_parent_frame>/bodyset/b</socket_parent_frame><socket_child_frame>/bodyset/c</socket_child_frame>"
      "<coordinates><Coordinate name=\"prz\"/><Coordinate name=\"ptx\"/><Coordinate name=\"pty\"/></coordinates></PlanarJoint>"
      "</objects></JointSet></Model></OpenSimDocument>";
  const Model m = parse_model(xml, "joints.osim");
  EXPECT_EQ(m.coordinates[m.coordinate_index("tx")].motion_type, MotionType::translational);
  EXPECT_EQ(m.coordinates[m.coordinate_index("rz")].motion_type, MotionType::rotational);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(m.dof()));
  q[m.coordinate_index("tx")] = 2.0;
  q[m.coordinate_index("q")] = std::numbers::pi / 2;
  q[m.coordinate_index("ptx")] = 1.0;
  const auto x = body_transforms(m, q);
  EXPECT_TRUE(x[m.body_index("a")].translation.isApprox(Eigen::Vector3d(2, 0, 0)));
  EXPECT_TRUE(x[m.body_index("b")].translation.isApprox(Eigen::Vector3d(2, 1, 0)));
  // The pin turns b by 90 deg about z, so c's x translation points along ground +y.
  EXPECT_TRUE(x[m.body_index("c")].translation.isApprox(Eigen::Vector3d(2, 2, 0), 1e-12));
}

}  // namespace
}  // namespace osimskin::osim
