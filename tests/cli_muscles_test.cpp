// End-to-end: `osimskin muscles MODEL MOTION --moment-arms ... -o DIR` and `--lengths` on arm26
// (a wrap cylinder and ellipsoid) against OpenSim 4.6's MuscleAnalysis files, layout and values;
// and the bad input it refuses with exit code 2.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "osimskin/io/storage.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::data;
using test::run_cli;

const std::string kArm26 = "opensim-models/Models/Arm26/arm26.osim";
const std::string kArm26Motion =
    "opensim-models/Tutorials/Computed_Muscle_Control/OutputReference/InverseKinematics/arm26_InverseKinematics.mot";

// The largest difference between two MuscleAnalysis-style tables with the same columns in the
// same order and the same times.
double worst_difference(const io::Table& ours, const io::Table& oracle) {
  EXPECT_EQ(ours.labels, oracle.labels);
  EXPECT_EQ(ours.rows(), oracle.rows());
  if (ours.labels != oracle.labels || ours.rows() != oracle.rows()) return 1e300;
  for (std::size_t r = 0; r < ours.rows(); ++r) EXPECT_NEAR(ours.time[r], oracle.time[r], 1e-9);
  return (ours.values - oracle.values).cwiseAbs().maxCoeff();
}

TEST(CliMuscles, MomentArmsAndLengthsFilesMatchOpenSimsMuscleAnalysis) {
  const auto dir = test::scratch_dir("cli-muscles-moment-arms");
  const auto r = run_cli("muscles '" + data(kArm26).string() + "' '" + data(kArm26Motion).string() +
                         "' --moment-arms r_shoulder_elev,r_elbow_flex -o '" + dir.string() + "' --lengths '" +
                         (dir / "Length.sto").string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  const auto live = data("opensim-live/arm26");
  for (const char* coord : {"r_shoulder_elev", "r_elbow_flex"}) {
    const std::string name = std::string("MomentArm_") + coord;
    const io::Table ours = io::read_storage(dir / (name + ".sto"));
    EXPECT_EQ(ours.name, name);
    // OpenSim prints 10 decimals; 1e-3 m is the tolerance, and we reach ~1e-10.
    EXPECT_LE(worst_difference(ours, io::read_storage(live / ("arm26_MuscleAnalysis_" + name + ".sto"))), 1e-9)
        << coord;
  }
  EXPECT_LE(worst_difference(io::read_storage(dir / "Length.sto"),
                             io::read_storage(live / "arm26_MuscleAnalysis_Length.sto")),
            1e-9);
}

TEST(CliMuscles, BadMomentArmRequestsAndWrapsExitTwoNamingTheCulprit) {
  const std::string model = "'" + data(kArm26).string() + "' '" + data(kArm26Motion).string() + "'";
  const auto dir = test::scratch_dir("cli-muscles-bad");
  auto r = run_cli("muscles " + model + " --moment-arms r_wrist -o '" + dir.string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no coordinate \"r_wrist\""), std::string::npos) << r.err;
  r = run_cli("muscles " + model + " --moment-arms r_elbow_flex");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("-o DIR"), std::string::npos) << r.err;
  // arm26 with one PathWrap naming a wrap object the model does not have.
  std::string text = test::slurp(data(kArm26));
  const std::string from = "<wrap_object>TRIlonghh</wrap_object>";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "<wrap_object>TRIlongXX</wrap_object>");
  const auto bad = dir / "arm26_bad_wrap.osim";
  std::ofstream(bad) << text;
  r = run_cli("muscles '" + bad.string() + "' '" + data(kArm26Motion).string() + "' --lengths '" +
              (dir / "l.sto").string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("wrap object \"TRIlongXX\" is not a wrap object of the model"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("arm26_bad_wrap.osim"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("TRIlong-wrap-ellipsoid"), std::string::npos) << r.err;  // the PathWrap's name
}

}  // namespace
}  // namespace osimskin
