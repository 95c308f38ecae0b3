// End-to-end tests of the joint and region measures of `osimskin quality` and of --subdivide in
// `quality`, `export` and `render`.
#include <cstdlib>
#include <fstream>
#include <optional>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_run.hpp"
#include "osimskin/render/image_writer.hpp"
#include "support/test_data.hpp"

namespace osimskin {
namespace {

using test::count_lines_starting;
using test::data;
using test::run_cli;

const std::string kGait = "opensim-models/Models/Gait2392_Simbody/subject01.osim";
const std::string kWalk = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/subject01_walk1_Kinematics.sto";
const std::string kHamner = "opensim-models/Models/Hamner/FullBodyModel_Hamner2010_v2_0.osim";
const std::string kRun = "opensim-models/Pipelines/Hamner/outputReference/ResultsIK/subject02_running_ik.mot";

std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Fits `model` into `dir`/body.fit and returns that path.
std::filesystem::path fit_into(const std::filesystem::path& dir, const std::string& model) {
  const auto fit = dir / "body.fit";
  const auto r = run_cli("-q fit " + quoted(data(model)) + " -o " + quoted(fit));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return fit;
}

// `osimskin --json quality MODEL MOTION --fit FIT OPTIONS`, expected to succeed; its JSON.
nlohmann::json quality_json(const std::string& model, const std::string& motion, const std::filesystem::path& fit,
                            const std::string& options) {
  const auto r = run_cli("--json quality " + quoted(data(model)) + " " + quoted(data(motion)) + " --fit " +
                         quoted(fit) + " " + options);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out);
}

// The whole output file `quality -o` wrote.
nlohmann::json read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

TEST(CliQuality, JointAndRegionMeasuresOnTheGait2392Walk) {
  const auto dir = test::scratch_dir("cli-quality-joints-gait");
  const auto fit = fit_into(dir, kGait);
  const auto r = run_cli("--json quality " + quoted(data(kGait)) + " " + quoted(data(kWalk)) + " --fit " + quoted(fit) +
                         " --every 100");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  // The flat fields of the first method, old and new.
  for (const char* key :
       {"volume_change_max", "bone_containment_min", "self_intersections_max", "foot_sole_error_max_m"}) {
    EXPECT_TRUE(j[key].is_number()) << key;
  }
  for (const char* key : {"region_volume_change_max", "joint_cross_section_min_ratio", "candy_wrapper_min_ratio"}) {
    EXPECT_TRUE(j[key].is_object()) << key;
  }
  // gait2392 has hips and knees and no arms.
  ASSERT_EQ(j["joints"].size(), 4u);
  EXPECT_TRUE(j["candy_wrapper_min_ratio"].empty());
  EXPECT_EQ(j["per_frame"].size(), 15u);  // frames 0, 100, ..., 1400
  // The fitted skin's own self-intersections at the bind pose, reported apart (the template's
  // pelvis folds; its toes touch each other, which is not counted).
  EXPECT_TRUE(j["self_intersections_rest"].is_number());
  EXPECT_FALSE(j["self_intersections_rest_by_regions"].contains("toes_r/toes_r"));
  for (const char* method : {"lbs", "dqs", "scape"}) {
    const auto& s = j["summary"][method];
    // Measured (2026-12): lbs knees 0.88, hips 0.97; dqs knees 0.98; scape knees 0.90. A ratio
    // of 0 would be a lost section, above 1.5 a plane cutting more than the limb.
    for (const char* joint : {"hip_r", "hip_l", "knee_r", "knee_l"}) {
      ASSERT_TRUE(s["joint_cross_section_min_ratio"][joint].is_number()) << method << " " << joint;
      const double ratio = s["joint_cross_section_min_ratio"][joint].get<double>();
      EXPECT_GT(ratio, 0.0) << method << " " << joint;
      EXPECT_LE(ratio, 1.5) << method << " " << joint;
      EXPECT_EQ(s["joint_cross_section_unmeasured_frames"][joint], 0) << method << " " << joint;
    }
    // Regions: every body with skin; the worst is the largest of them (measured: pelvis 8 %).
    const auto& regions = s["region_volume_change_max"];
    for (const char* body : {"pelvis", "femur_r", "femur_l", "tibia_r", "tibia_l", "torso"}) {
      ASSERT_TRUE(regions[body].is_number()) << method << " " << body;
      EXPECT_GE(regions[body].get<double>(), 0.0);
      EXPECT_LT(regions[body].get<double>(), 0.5) << method << " " << body;
    }
    double largest = 0.0;
    for (const auto& [body, value] : regions.items()) largest = std::max(largest, value.get<double>());
    EXPECT_EQ(s["region_volume_change_worst"]["value"].get<double>(), largest);
    EXPECT_TRUE(regions.contains(s["region_volume_change_worst"]["body"].get<std::string>()));
    EXPECT_TRUE(s["joint_cross_section_worst"]["joint"].is_string());
    // Self-intersections located by region pair: no pair of regions holds more than the worst
    // frame's total, and each pair of regions names two bodies of the model, never two toes.
    std::size_t by_regions_max = 0;
    for (const auto& [where, n] : s["self_intersections_max_by_regions"].items()) {
      EXPECT_NE(where.find('/'), std::string::npos) << where;
      EXPECT_NE(where, "toes_r/toes_r");
      EXPECT_NE(where, "toes_l/toes_l");
      by_regions_max = std::max(by_regions_max, n.get<std::size_t>());
    }
    EXPECT_LE(by_regions_max, s["self_intersections_max"].get<std::size_t>()) << method;
  }
  // Knees: LBS loses more section than DQS (measured 0.88 against 0.98).
  for (const char* knee : {"knee_r", "knee_l"}) {
    EXPECT_LT(j["summary"]["lbs"]["joint_cross_section_min_ratio"][knee].get<double>(),
              j["summary"]["dqs"]["joint_cross_section_min_ratio"][knee].get<double>())
        << knee;
  }
  const auto& frame = j["per_frame"][0];
  EXPECT_EQ(frame["joint_cross_section_ratio"].size(), 4u);
  EXPECT_TRUE(frame["region_volume_change"]["pelvis"].is_number());
  EXPECT_TRUE(frame["region_volume_change_worst"]["body"].is_string());
}

// --volume (deform/volume_correction.hpp) on the Hamner run, DQS, every 60th frame: by default the
// joints' volume is held and the whole body stays within the 2 % (0.44 % measured), free
// it is DQS as Kavan et al. (2.65 % measured, over the aim); the deep bones stay inside either way.
TEST(CliQuality, VolumeKeptAtTheJointsByDefault) {
  const auto dir = test::scratch_dir("cli-quality-volume");
  const auto fit = fit_into(dir, kHamner);
  auto summary = [&](const std::string& volume) {
    const auto r = run_cli("--json quality " + quoted(data(kHamner)) + " " + quoted(data(kRun)) + " --fit " +
                           quoted(fit) + " --deform dqs --every 60" + volume);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out)["summary"]["dqs"];
  };
  const auto kept = summary(""), free = summary(" --volume free");
  EXPECT_EQ(kept["deform"], "dqs, volume kept, contact");
  EXPECT_EQ(free["deform"], "dqs, contact");
  EXPECT_LT(kept["volume_change_max"].get<double>(), 0.02);
  EXPECT_GT(free["volume_change_max"].get<double>(), 0.02);
  EXPECT_GE(kept["bone_containment_min"].get<double>(), 0.99);
  EXPECT_GE(free["bone_containment_min"].get<double>(), 0.99);
  const auto bad = run_cli("quality " + quoted(data(kHamner)) + " " + quoted(data(kRun)) + " --fit " + quoted(fit) +
                           " --volume some");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--volume"), std::string::npos) << bad.err;
}

// --contact (deform/skin_contact.hpp) on the gait2392 walk, every 50th frame: the skinning
// presses the buttocks, the groin and the inner thighs into each other (DQS 77 crossing pairs at
// most, SCAPE 78, measured), contact leaves none, and the whole-skin volume step gives back what
// it dents (0.00-0.01 % measured); lbs, the baseline, runs without it.
TEST(CliQuality, ContactLeavesNoCrossingOnTheWalk) {
  const auto dir = test::scratch_dir("cli-quality-contact");
  const auto fit = fit_into(dir, kGait);
  auto quality = [&](const std::string& options) { return quality_json(kGait, kWalk, fit, "--every 50" + options); };
  const auto on = quality(" --deform all -o " + quoted(dir / "q.json")), off = quality(" --deform dqs --contact off");
  for (const char* method : {"dqs", "scape"}) {
    const auto& s = on["summary"][method];
    EXPECT_NE(s["deform"].get<std::string>().find("contact"), std::string::npos) << method;
    EXPECT_EQ(s["self_intersections_max"], 0) << method;
    EXPECT_EQ(s["self_intersections_unforced_max"], 0) << method;
    EXPECT_GT(s["contact"]["self_intersections_before_max"].get<int>(), 20) << method;
    EXPECT_GT(s["contact"]["max_move_m"].get<double>(), 0.0) << method;
    EXPECT_LE(s["contact"]["max_move_m"].get<double>(), 0.04) << method;  // 2 max_push; measured 21 mm
    EXPECT_LT(s["volume_change_max"].get<double>(), 0.005) << method;
    EXPECT_GE(s["bone_containment_min"].get<double>(), 0.99) << method;
    EXPECT_LT(s["foot_sole_error_max_m"].get<double>(), 0.005) << method;
  }
  EXPECT_FALSE(on["summary"]["lbs"].contains("contact"));
  EXPECT_GT(on["summary"]["lbs"]["self_intersections_max"].get<int>(), 0);
  const auto& dqs_off = off["summary"]["dqs"];
  EXPECT_EQ(dqs_off["deform"], "dqs, volume kept");
  EXPECT_GT(dqs_off["self_intersections_max"].get<int>(), 20);
  EXPECT_FALSE(dqs_off.contains("contact"));
  std::ifstream in(dir / "q.json");
  const auto full = nlohmann::json::parse(in);
  ASSERT_EQ(full["per_frame"]["dqs"].size(), 30u);
  for (const auto& frame : full["per_frame"]["dqs"]) EXPECT_EQ(frame["self_intersections"], 0) << frame["frame"];
  const auto bad = run_cli("quality " + quoted(data(kGait)) + " " + quoted(data(kWalk)) + " --fit " + quoted(fit) +
                           " --contact some");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--contact"), std::string::npos) << bad.err;
}

// The run's arms swing the hands' bones into the hips' skin; with contact the arm gives way and no
// pair is left (every 20th frame: measured 548 pairs before contact, none after; the arm moved up
// to 3.9 cm in 10 of the 30 frames).
TEST(CliQuality, ContactMovesTheBuriedHandsOutOnTheRun) {
  const auto dir = test::scratch_dir("cli-quality-contact-run");
  const auto fit = fit_into(dir, kHamner);
  auto quality = [&](const std::string& options) {
    return quality_json(kHamner, kRun, fit, "--deform dqs --every 20" + options);
  };
  const auto on = quality(" -o " + quoted(dir / "q.json")),
             off = quality(" --contact off -o " + quoted(dir / "off.json"));
  const auto& s = on["summary"]["dqs"];
  EXPECT_EQ(s["self_intersections_max"], 0);
  EXPECT_GT(s["contact"]["self_intersections_before_max"].get<int>(), 100);
  EXPECT_GT(s["contact"]["hand_shift_max_m"].get<double>(), 0.01);
  EXPECT_LE(s["contact"]["hand_shift_max_m"].get<double>(), 0.07 + 1e-9);  // the frame's bound
  EXPECT_LT(s["volume_change_max"].get<double>(), 0.02);
  EXPECT_GE(s["bone_containment_min"].get<double>(), 0.99);
  // Without contact, frames where a hand's bones lie in the hip's skin (forced pairs).
  const auto full_off = read_json(dir / "off.json");
  int forced_frames = 0;
  for (const auto& frame : full_off["per_frame"]["dqs"])
    forced_frames += frame["self_intersections_forced"].get<int>() > 0;
  EXPECT_GT(forced_frames, 5);
  EXPECT_GT(off["summary"]["dqs"]["self_intersections_max"].get<int>(), 100);
  const auto full_on = read_json(dir / "q.json");
  int shifted = 0;
  for (const auto& frame : full_on["per_frame"]["dqs"]) {
    EXPECT_EQ(frame["self_intersections"], 0) << frame["frame"];
    shifted += frame["hand_shift_m"].get<double>() > 0.0;
  }
  EXPECT_GT(shifted, 0);
  EXPECT_LT(shifted, 30) << "the arms move only where a hand is buried";
}

// The skinning methods themselves (--contact off: contact's dents at a flexed elbow would read as
// a smaller section).
TEST(CliQuality, LbsCollapsesMoreThanDqsOnTheHamnerRun) {
  const auto dir = test::scratch_dir("cli-quality-joints-hamner");
  const auto fit = fit_into(dir, kHamner);
  const auto r = run_cli("--json quality " + quoted(data(kHamner)) + " " + quoted(data(kRun)) + " --fit " +
                         quoted(fit) + " --deform all --every 20 --contact off -o " + quoted(dir / "q.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["joints"].size(), 6u);  // hips, knees and elbows
  const auto& lbs = j["summary"]["lbs"];
  const auto& dqs = j["summary"]["dqs"];
  // Knees in the running swing (about 120 degrees of flexion): measured lbs 0.72-0.76, dqs
  // 0.92-0.94. Asserted: LBS below DQS by at least 0.05.
  for (const char* knee : {"knee_r", "knee_l"}) {
    EXPECT_LT(lbs["joint_cross_section_min_ratio"][knee].get<double>() + 0.05,
              dqs["joint_cross_section_min_ratio"][knee].get<double>())
        << knee;
  }
  // Forearms: measured lbs 0.990, dqs 0.998 (little forearm twist when running). LBS loses at
  // least as much as DQS, within 0.002; both keep most of the section.
  for (const char* forearm : {"forearm_r", "forearm_l"}) {
    ASSERT_TRUE(lbs["candy_wrapper_min_ratio"][forearm].is_number()) << forearm;
    const double l = lbs["candy_wrapper_min_ratio"][forearm].get<double>(),
                 d = dqs["candy_wrapper_min_ratio"][forearm].get<double>();
    EXPECT_LE(l, d + 0.002) << forearm;
    EXPECT_GT(l, 0.5) << forearm;
    EXPECT_LE(d, 1.05) << forearm;
  }
  for (const char* elbow : {"elbow_r", "elbow_l"})
    EXPECT_TRUE(lbs["joint_cross_section_min_ratio"][elbow].is_number()) << elbow;
  std::ifstream in(dir / "q.json");
  const auto full = nlohmann::json::parse(in);
  EXPECT_EQ(full["per_frame"]["dqs"].size(), 30u);
  EXPECT_TRUE(full["per_frame"]["lbs"][0]["candy_wrapper_ratio"]["forearm_r"].is_number());
}

TEST(CliSubdivide, ExportAndRenderTheSubdividedSkin) {
  const auto dir = test::scratch_dir("cli-subdivide");
  const auto fit = fit_into(dir, kGait);
  const std::string inputs = quoted(data(kGait)) + " " + quoted(data(kWalk)) + " --fit " + quoted(fit);
  auto r = run_cli("-q export " + inputs + " --frame 700 -o " + quoted(dir / "plain.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("-q export " + inputs + " --subdivide --frame 700 -o " + quoted(dir / "fine.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // One Loop level of a closed mesh: V' = V + E = V + 3F/2, F' = 4F (about 4x the vertices).
  const std::size_t v = count_lines_starting(dir / "plain.obj", "v "),
                    f = count_lines_starting(dir / "plain.obj", "f ");
  EXPECT_EQ(count_lines_starting(dir / "fine.obj", "v "), v + 3 * f / 2);
  EXPECT_EQ(count_lines_starting(dir / "fine.obj", "f "), 4 * f);
  // glTF, skinned and baked, carries the finer skin.
  for (const char* form : {"skinned", "baked"}) {
    r = run_cli("--json export " + inputs + " --subdivide --gltf " + form + " --frames 600:640 -o " +
                quoted(dir / (std::string(form) + ".glb")));
    ASSERT_EQ(r.exit_code, 0) << form << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["vertices"].get<std::size_t>(), v + 3 * f / 2) << form;
    EXPECT_EQ(j["triangles"].get<std::size_t>(), 4 * f) << form;
  }
  // A picture of the subdivided skin with muscle colours.
  const std::string so =
      "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/OutputReference/ResultsStaticOptimization/"
      "subject01_StaticOptimization_activation.sto";
  const auto png = dir / "fine.png";
  r = run_cli("render " + inputs + " --activations " + quoted(data(so)) +
              " --subdivide --frame 700 --size 480x270 --layout skin -o " + quoted(png));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const render::Image image = render::read_png(png);
  EXPECT_EQ(image.width, 480);
  int skin = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const auto p = image.at(x, y);
      skin += p[0] > p[2] + 35 && p[0] > 120;
    }
  }
  EXPECT_GT(skin, image.width * image.height / 100) << "skin-coloured pixels";
  // Quality on the subdivided body says so.
  r = run_cli("--json quality " + inputs + " --subdivide --deform dqs --every 700");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto q = nlohmann::json::parse(r.out);
  EXPECT_TRUE(q["subdivided"].get<bool>());
  EXPECT_EQ(q["vertices"].get<std::size_t>(), v + 3 * f / 2);
  EXPECT_TRUE(q["joint_cross_section_min_ratio"]["knee_r"].is_number());
}

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(CliSubdivide, TheFitCacheKeepsTheFitAsFitted) {
  const auto dir = test::scratch_dir("cli-subdivide-cache");
  const ScopedEnv cache("XDG_CACHE_HOME", (dir / "cache").string());
  const std::string inputs = quoted(data(kGait)) + " " + quoted(data(kWalk)) + " --frame 100";
  auto r = run_cli("export " + inputs + " --subdivide -o " + quoted(dir / "fine.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("fitted the makehuman template"), std::string::npos) << r.out;
  r = run_cli("export " + inputs + " -o " + quoted(dir / "plain.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("using the cached fit"), std::string::npos) << r.out;
  const std::size_t f = count_lines_starting(dir / "plain.obj", "f ");
  EXPECT_EQ(count_lines_starting(dir / "fine.obj", "f "), 4 * f);
}

TEST(CliSubdivide, EveryDeformingCommandTakesTheFlag) {
  for (const char* command : {"quality", "render", "export", "view"}) {
    const auto r = run_cli(std::string(command) + " --help");
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find("--subdivide"), std::string::npos) << command;
  }
}

}  // namespace
}  // namespace osimskin
