// End-to-end: the built `osimskin ik` command on OpenSim's gait2354 pipeline, its outputs, its
// JSON summary and its exit codes for bad input.
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <nlohmann/json.hpp>

#include "osimskin/io/storage.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

namespace fs = std::filesystem;

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

// Runs the CLI with `args`; stdout and stderr go to files in `dir`. Returns the exit code.
int run_cli(const std::string& args, const fs::path& dir, std::string* out = nullptr, std::string* err = nullptr) {
  const fs::path o = dir / "stdout.txt", e = dir / "stderr.txt";
  const std::string command = std::string("'") + OSIMSKIN_CLI + "' " + args + " >" + quoted(o) + " 2>" + quoted(e);
  const int status = std::system(command.c_str());
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  if (out) *out = slurp(o);
  if (err) *err = slurp(e);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const fs::path kPipeline = "opensim-models/Pipelines/Gait2354_Simbody";

TEST(CliIK, Gait2354WritesAMotionThatReadsBackAndAJsonSummary) {
  const auto dir = test::scratch_dir("cli_ik");
  const fs::path model = test::data((kPipeline / "OutputReference/subject01_simbody.osim").string());
  const fs::path trc = test::data((kPipeline / "subject01_walk1.trc").string());
  const fs::path setup = test::data((kPipeline / "subject01_Setup_IK.xml").string());
  std::string out, err;
  const int rc = run_cli("--json ik " + quoted(model) + " " + quoted(trc) + " --setup " + quoted(setup) + " -o " +
                             quoted(dir / "walk_ik.mot") + " --errors " + quoted(dir / "errors.sto"),
                         dir, &out, &err);
  ASSERT_EQ(rc, 0) << err;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j.at("frames").get<int>(), 73);
  EXPECT_GT(j.at("rms_error_mean").get<double>(), 0.005);
  EXPECT_LT(j.at("rms_error_max").get<double>(), 0.03);
  EXPECT_GE(j.at("max_error_max").get<double>(), j.at("rms_error_max").get<double>());
  EXPECT_GT(j.at("frames_per_second").get<double>(), 0.0);
  EXPECT_GT(j.at("seconds").get<double>(), 0.0);

  const osim::Model m = osim::read_model(model);
  const io::Table mot = io::read_storage(dir / "walk_ik.mot");
  EXPECT_EQ(mot.name, "Coordinates");
  ASSERT_TRUE(mot.header_in_degrees.has_value());
  EXPECT_TRUE(*mot.header_in_degrees);
  EXPECT_EQ(mot.rows(), 73u);
  EXPECT_EQ(mot.labels.size(), m.dof());
  // OpenSim's column order.
  EXPECT_EQ(mot.labels,
            io::read_storage(test::data((kPipeline / "OutputReference/subject01_walk1_ik.mot").string())).labels);
  EXPECT_NEAR(mot.time.front(), 0.4, 1e-9);
  EXPECT_NEAR(mot.time.back(), 1.6, 1e-9);
  // Compare with OpenSim's own result: within half a degree everywhere.
  const osim::Motion ours = osim::read_motion(m, dir / "walk_ik.mot");
  const osim::Motion theirs =
      osim::read_motion(m, test::data((kPipeline / "OutputReference/subject01_walk1_ik.mot").string()));
  ASSERT_EQ(ours.frames(), theirs.frames());
  for (std::size_t c = 0; c < m.dof(); ++c) {
    if (m.coordinates[c].motion_type != osim::MotionType::rotational) continue;
    const double worst =
        (ours.q.col(static_cast<Eigen::Index>(c)) - theirs.q.col(static_cast<Eigen::Index>(c))).cwiseAbs().maxCoeff();
    EXPECT_LT(worst * 180.0 / 3.141592653589793, 0.5) << m.coordinates[c].name;
  }
  const io::Table errors = io::read_storage(dir / "errors.sto");
  EXPECT_EQ(errors.labels, (std::vector<std::string>{"total_squared_error", "marker_error_RMS", "marker_error_max"}));
  EXPECT_EQ(errors.rows(), 73u);

  // --time narrows the range; without --json the command talks.
  ASSERT_EQ(run_cli("ik " + quoted(model) + " " + quoted(trc) + " --setup " + quoted(setup) + " --time 1.0:1.1 -o " +
                        quoted(dir / "short.mot"),
                    dir, &out, &err),
            0)
      << err;
  EXPECT_EQ(io::read_storage(dir / "short.mot").rows(), 7u);
  EXPECT_NE(out.find("wrote"), std::string::npos) << out;
}

// OpenSim's Rajagopal pipeline walk through the command, as a user runs it: the model (OpenSim
// 4.6's Scale output) named on the command line, the setup as published. Every frame's RMS
// marker error is at most 0.5 mm above OpenSim 4.6's (opensim-live/ik_rajagopal_walk), and the
// JSON says that a bound restart (osim/ik.hpp) was needed for it.
TEST(CliIK, RajagopalWalkIsNeverWorseThanOpenSimInAnyFrame) {
  const auto dir = test::scratch_dir("cli_ik_rajagopal");
  const fs::path model = test::data("opensim-live/scale_rajagopal_walk/subject_scaled_walk.osim");
  const fs::path trc = test::data("opensim-models/Pipelines/Rajagopal/ExpData/motion_capture_walk.trc");
  const fs::path setup = test::data("opensim-models/Pipelines/Rajagopal/IK/ik_setup_walk.xml");
  std::string out, err;
  ASSERT_EQ(run_cli("--json ik " + quoted(model) + " " + quoted(trc) + " --setup " + quoted(setup) + " -o " +
                        quoted(dir / "walk_ik.mot") + " --errors " + quoted(dir / "errors.sto"),
                    dir, &out, &err),
            0)
      << err;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j.at("frames").get<int>(), 238);
  EXPECT_GE(j.at("restarted_frames").get<int>(), 1);
  EXPECT_EQ(j.at("unconverged_frames").get<int>(), 0);
  const io::Table ours = io::read_storage(dir / "errors.sto");
  const io::Table theirs = io::read_storage(test::data("opensim-live/ik_rajagopal_walk/walk_ik_marker_errors.sto"));
  ASSERT_EQ(ours.rows(), theirs.rows());
  double ours_mean = 0.0, theirs_mean = 0.0;
  for (Eigen::Index f = 0; f < ours.values.rows(); ++f) {
    EXPECT_LE(ours.values(f, 1), theirs.values(f, 1) + 0.5e-3) << "t = " << ours.time[static_cast<std::size_t>(f)];
    ours_mean += ours.values(f, 1) / static_cast<double>(ours.rows());
    theirs_mean += theirs.values(f, 1) / static_cast<double>(theirs.rows());
  }
  EXPECT_LT(ours_mean, theirs_mean);
  EXPECT_NEAR(j.at("rms_error_mean").get<double>(), ours_mean, 1e-9);
  EXPECT_EQ(io::read_storage(dir / "walk_ik.mot").labels,
            io::read_storage(test::data("opensim-live/ik_rajagopal_walk/ik_output_walk.mot")).labels);
}

TEST(CliIK, BadInputExitsWithTwoAndSaysWhy) {
  const auto dir = test::scratch_dir("cli_ik_bad");
  const fs::path model = test::data((kPipeline / "OutputReference/subject01_simbody.osim").string());
  const fs::path trc = test::data((kPipeline / "subject01_walk1.trc").string());
  std::string err;
  // A .trc that is not one.
  std::ofstream(dir / "bad.trc") << "PathFileType\t4\t(X/Y/Z)\tbad.trc\nthis is not a trc header\n";
  EXPECT_EQ(run_cli("ik " + quoted(model) + " " + quoted(dir / "bad.trc") + " -o " + quoted(dir / "x.mot"), dir,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("bad.trc"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "x.mot"));
  // A time range outside the data.
  EXPECT_EQ(run_cli("ik " + quoted(model) + " " + quoted(trc) + " --time 50:60 -o " + quoted(dir / "x.mot"), dir,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("outside the marker data"), std::string::npos) << err;
  EXPECT_EQ(run_cli("ik " + quoted(model) + " " + quoted(trc) + " --time soon -o " + quoted(dir / "x.mot"), dir,
                    nullptr, &err),
            2);
  // No marker shared with the model: every marker name on the .trc's fourth line prefixed.
  {
    std::ifstream in(trc);
    std::string line, text;
    int n = 0;
    while (std::getline(in, line)) {
      if (++n == 4) {
        std::stringstream cells(line);
        std::string cell, renamed;
        int k = 0;
        while (std::getline(cells, cell, '\t')) {
          if (k++ > 0) renamed += '\t';
          renamed += (k > 2 && !cell.empty() && cell != "\r") ? "zz_" + cell : cell;
        }
        line = renamed;
      }
      text += line + "\n";
    }
    std::ofstream(dir / "renamed.trc") << text;
  }
  EXPECT_EQ(run_cli("ik " + quoted(model) + " " + quoted(dir / "renamed.trc") + " -o " + quoted(dir / "x.mot"), dir,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("no marker"), std::string::npos) << err;
  // Every marker missing in one frame.
  {
    std::ifstream in(trc);
    std::string line, text;
    int n = 0;
    while (std::getline(in, line)) {
      if (++n == 40) {  // a data row: keep the frame number and time, blank every coordinate
        std::stringstream cells(line);
        std::string frame, time;
        std::getline(cells, frame, '\t');
        std::getline(cells, time, '\t');
        line = frame + "\t" + time;
        for (int k = 0; k < 41 * 3; ++k) line += "\tNaN";
      }
      text += line + "\n";
    }
    std::ofstream(dir / "holes.trc") << text;
  }
  EXPECT_EQ(run_cli("ik " + quoted(model) + " " + quoted(dir / "holes.trc") + " -o " + quoted(dir / "x.mot"), dir,
                    nullptr, &err),
            2);
  EXPECT_NE(err.find("all NaN"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "x.mot"));
}

}  // namespace
}  // namespace osimskin
