// End to end: outputs that would destroy a file. Regressions from the hostile-input pass: an
// input named as an output was overwritten with exit 0, two outputs of one command on one path
// lost one of them, and an output path that was a device or a symbolic link was replaced by a
// regular file.
#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "cli_run.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

namespace fs = std::filesystem;
using test::data;
using test::run_cli;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

struct Copies {
  fs::path dir, model, motion, trc;
};

// Private copies of a model, a motion and a marker file, so that a failure cannot hurt the shared data.
Copies copies(const std::string& name) {
  Copies c;
  c.dir = test::scratch_dir(name);
  const fs::path pipeline = data("opensim-models/Pipelines/Gait2354_Simbody");
  c.model = c.dir / "model.osim";
  c.motion = c.dir / "walk.mot";
  c.trc = c.dir / "walk.trc";
  fs::copy_file(pipeline / "OutputReference/subject01_simbody.osim", c.model);
  fs::copy_file(pipeline / "OutputReference/subject01_walk1_ik.mot", c.motion);
  fs::copy_file(pipeline / "subject01_walk1.trc", c.trc);
  return c;
}

TEST(CliOutputs, AnInputNamedAsAnOutputIsRefusedAndLeftAsItWas) {
  const Copies c = copies("cli-outputs-input");
  const std::string model = test::slurp(c.model), motion = test::slurp(c.motion), trc = test::slurp(c.trc);
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"kinematics " + q(c.model) + " " + q(c.motion) + " --bodies " + q(c.motion), "is also the input MOTION"},
      {"kinematics " + q(c.model) + " " + q(c.motion) + " --bodies " + q(c.dir / "." / "model.osim"),
       "is also the input MODEL"},
      {"fit " + q(c.model) + " -o " + q(c.model), "is also the input MODEL"},
      {"fit " + q(c.model) + " -o " + q(c.dir / "a.fit") + " --report " + q(c.model), "is also the input MODEL"},
      {"ik " + q(c.model) + " " + q(c.trc) + " -o " + q(c.trc), "is also the input MARKERS"},
      {"muscles " + q(c.model) + " " + q(c.motion) + " --lengths " + q(c.motion), "is also the input MOTION"},
      {"quality " + q(c.model) + " " + q(c.motion) + " -o " + q(c.model), "is also the input MODEL"},
      {"render " + q(c.model) + " " + q(c.motion) + " -o " + q(c.motion), "is also the input MOTION"},
      {"export " + q(c.model) + " " + q(c.motion) + " --frame 0 -o " + q(c.dir / "s.obj") + " --bones " +
           q(c.dir / "s.obj"),
       "is also the output -o"},
      {"kinematics " + q(c.model) + " " + q(c.motion) + " --bodies " + q(c.dir / "k.sto") + " --markers " +
           q(c.dir / "k.sto"),
       "is also the output --bodies"},
  };
  for (const auto& k : cases) {
    const auto r = run_cli(k.args);
    EXPECT_EQ(r.exit_code, 2) << k.args << "\n" << r.err;
    EXPECT_NE(r.err.find(k.expect), std::string::npos) << k.args << "\n" << r.err;
  }
  EXPECT_EQ(test::slurp(c.model), model);
  EXPECT_EQ(test::slurp(c.motion), motion);
  EXPECT_EQ(test::slurp(c.trc), trc);
  EXPECT_FALSE(fs::exists(c.dir / "k.sto"));
  EXPECT_FALSE(fs::exists(c.dir / "s.obj"));
  EXPECT_FALSE(fs::exists(c.dir / "a.fit"));
  // A hard link to the motion is the motion.
  fs::create_hard_link(c.motion, c.dir / "same.mot");
  const auto r = run_cli("kinematics " + q(c.model) + " " + q(c.motion) + " --bodies " + q(c.dir / "same.mot"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(test::slurp(c.motion), motion);
}

TEST(CliOutputs, ADeviceOrASymbolicLinkAsOutputIsWrittenThroughNotReplaced) {
  const Copies c = copies("cli-outputs-device");
  auto r = run_cli("kinematics " + q(c.model) + " " + q(c.motion) + " --bodies /dev/null");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  if (fs::is_character_file("/dev/full")) {
    r = run_cli("kinematics " + q(c.model) + " " + q(c.motion) + " --bodies /dev/full");
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("/dev/full"), std::string::npos) << r.err;
    EXPECT_TRUE(fs::is_character_file("/dev/full"));
  }
  const fs::path target = c.dir / "bodies.sto", link = c.dir / "link.sto";
  std::ofstream(target) << "old";
  fs::create_symlink(target, link);
  r = run_cli("kinematics " + q(c.model) + " " + q(c.motion) + " --bodies " + q(link));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(link)));
  EXPECT_NE(test::slurp(target).find("endheader"), std::string::npos);
  // A FIFO nobody reads: refused at once instead of waiting.
  const fs::path fifo = c.dir / "pipe.sto";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  r = run_cli("kinematics " + q(c.model) + " " + q(c.motion) + " --bodies " + q(fifo));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("FIFO"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_fifo(fifo));
}

// Regression: a motion or model that never ends was read until memory ran out.
TEST(CliOutputs, AnInputThatNeverEndsIsRefusedAtOnce) {
  const Copies c = copies("cli-inputs-device");
  auto r = run_cli("kinematics " + q(c.model) + " /dev/urandom --bodies " + q(c.dir / "b.sto"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("/dev/urandom: is a device"), std::string::npos) << r.err;
  r = run_cli("kinematics /dev/zero " + q(c.motion) + " --bodies " + q(c.dir / "b.sto"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("/dev/zero: is a device"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(c.dir / "b.sto"));
}

}  // namespace
}  // namespace osimskin
