// Inverse kinematics against OpenSim's own IK results, and its handling of setups, weights,
// missing markers, locked, clamped and coupled coordinates, coordinate tasks and bad input.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/io/storage.hpp"
#include "osimskin/io/trc.hpp"
#include "osimskin/osim/ik.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/model.hpp"
#include "osimskin/osim/motion.hpp"
#include "support/test_data.hpp"

namespace osimskin::osim {
namespace {

namespace fs = std::filesystem;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

const fs::path kGait2354 = "opensim-models/Pipelines/Gait2354_Simbody";
const fs::path kHamner = "opensim-models/Pipelines/Hamner";

struct Gait2354 {
  IKSetup setup = read_ik_setup(test::data((kGait2354 / "subject01_Setup_IK.xml").string()));
  Model model = read_model(test::data((kGait2354 / "OutputReference/subject01_simbody.osim").string()));
  io::MarkerTable trc = io::read_trc(setup.marker_file);
};

const Gait2354& gait2354() {
  static const Gait2354 g;
  return g;
}

struct Comparison {
  std::size_t frames = 0;
  double worst_ratio = 0.0;  // ours / OpenSim's weighted squared marker error, worst frame
  double best_ratio = 1e300;
  std::size_t worst_ratio_frame = 0;
  double worst_goal_ratio = 0.0;  // the same for the whole goal (markers and coordinate tasks)
  double worst_angle_deg = 0.0;   // rotational coordinates
  std::string worst_angle_coordinate;
  double worst_translation_m = 0.0;  // translational coordinates
  std::string worst_translation_coordinate;
  double worst_rms_m = 0.0;
  std::size_t unconverged = 0;
};

// Solves the setup's time range and compares each frame of OpenSim's result (matched by nearest
// time: OpenSim 3.x stamped frames start + i / rate, the .trc rounds them to 1 ms) with ours:
// our weighted squared marker error over that of OpenSim's coordinates evaluated with the same
// objective and data, and the coordinates themselves.
Comparison compare_with_opensim(const Model& model, const io::MarkerTable& trc, const IKSetup& setup,
                                const fs::path& opensim_mot) {
  IKSolver solver(model, trc, setup);
  const IKRun run = solve_range(solver, setup.time_start, setup.time_end);
  const Motion reference = read_motion(model, opensim_mot, AngleUnits::degrees);
  Comparison c;
  for (const auto& f : run.frames) c.unconverged += f.converged ? 0 : 1;
  for (std::size_t r = 0; r < reference.frames(); ++r) {
    const double t = reference.time[r];
    std::size_t best = 0;
    for (std::size_t k = 1; k < run.time.size(); ++k) {
      if (std::abs(run.time[k] - t) < std::abs(run.time[best] - t)) best = k;
    }
    if (std::abs(run.time[best] - t) > 0.5 / trc.data_rate_hz) continue;  // a frame we did not solve
    const IKFrameResult& ours = run.frames[best];
    const Eigen::VectorXd theirs_q =
        Eigen::Map<const Eigen::VectorXd>(reference.frame(r), static_cast<Eigen::Index>(model.dof()));
    const IKFrameResult theirs = solver.evaluate(run.frame_index[best], theirs_q);
    ++c.frames;
    const double ratio = ours.weighted_squared_error / theirs.weighted_squared_error;
    if (ratio > c.worst_ratio) {
      c.worst_ratio = ratio;
      c.worst_ratio_frame = run.frame_index[best];
    }
    c.best_ratio = std::min(c.best_ratio, ratio);
    c.worst_goal_ratio = std::max(c.worst_goal_ratio, ours.goal / theirs.goal);
    c.worst_rms_m = std::max(c.worst_rms_m, ours.rms_error);
    for (std::size_t q = 0; q < model.dof(); ++q) {
      const auto& coord = model.coordinates[q];
      const double d = std::abs(ours.q[static_cast<Eigen::Index>(q)] - theirs.q[static_cast<Eigen::Index>(q)]);
      if (coord.motion_type == MotionType::rotational) {
        if (d * kRadToDeg > c.worst_angle_deg) {
          c.worst_angle_deg = d * kRadToDeg;
          c.worst_angle_coordinate = fmt::format("{} at t={:.4f}", coord.name, t);
        }
      } else if (d > c.worst_translation_m) {
        c.worst_translation_m = d;
        c.worst_translation_coordinate = fmt::format("{} at t={:.4f}", coord.name, t);
      }
    }
  }
  std::cout << fmt::format(
      "IK vs OpenSim ({}): {} frames; error ratio ours/OpenSim {:.8f} .. {:.8f} (worst at frame {}), worst goal ratio "
      "{:.8f}; worst angle difference {:.4f} deg ({}), worst translation difference {:.3g} m ({}); worst RMS {:.4g} m; "
      "{:.0f} frames/s\n",
      opensim_mot.filename().string(), c.frames, c.best_ratio, c.worst_ratio, c.worst_ratio_frame, c.worst_goal_ratio,
      c.worst_angle_deg, c.worst_angle_coordinate, c.worst_translation_m, c.worst_translation_coordinate, c.worst_rms_m,
      static_cast<double>(run.frames.size()) / run.seconds);
  return c;
}

// An in-memory marker table holding the model's own markers at poses q (one frame each).
io::MarkerTable synthetic_trc(const Model& model, const std::vector<Eigen::VectorXd>& poses) {
  io::MarkerTable t;
  t.file = "synthetic.trc";
  t.data_rate_hz = 100;
  t.camera_rate_hz = 100;
  t.units = "m";
  for (const auto& m : model.markers) t.markers.push_back(m.name);
  t.xyz.resize(static_cast<Eigen::Index>(poses.size()), static_cast<Eigen::Index>(3 * model.markers.size()));
  std::vector<RigidTransform> x(model.bodies.size());
  std::vector<Eigen::Vector3d> p(model.markers.size());
  for (std::size_t f = 0; f < poses.size(); ++f) {
    t.time.push_back(0.01 * static_cast<double>(f));
    t.frame_numbers.push_back(static_cast<int>(f + 1));
    Eigen::VectorXd q = poses[f];
    apply_couplers(model, q);
    body_transforms(model, q.data(), x);
    marker_positions(model, x, p);
    for (std::size_t m = 0; m < p.size(); ++m) {
      t.xyz.block<1, 3>(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(3 * m)) = p[m].transpose();
    }
  }
  return t;
}

// ---------------------------------------------------------------------------------------------
// Agreement with OpenSim

// OpenSim's result for this very setup, model and data (OutputReference). Tolerances: our
// weighted squared marker error at most 0.1% above the error of OpenSim's coordinates (evaluated
// with the same objective), in every frame; every rotational coordinate within 0.5 deg of
// OpenSim's (OpenSim's own tests accept 0.2 deg); translations within 1 mm.
TEST(IK, Gait2354MatchesOpenSimEveryFrame) {
  const auto& g = gait2354();
  const Comparison c = compare_with_opensim(
      g.model, g.trc, g.setup, test::data((kGait2354 / "OutputReference/subject01_walk1_ik.mot").string()));
  EXPECT_EQ(c.frames, 73u);  // 0.4 .. 1.6 s at 60 Hz
  EXPECT_EQ(c.unconverged, 0u);
  EXPECT_LE(c.worst_ratio, 1.001);
  EXPECT_LE(c.worst_goal_ratio, 1.001);
  EXPECT_LE(c.worst_angle_deg, 0.5) << c.worst_angle_coordinate;
  EXPECT_LE(c.worst_translation_m, 1e-3) << c.worst_translation_coordinate;
}

// The Hamner running capture with its setup (76 marker tasks, 37 markers shared with the model,
// every coordinate clamped, 8 locked). The published ResultsIK/subject02_running_ik.mot is not
// OpenSim's result for this model: the setup names model_file subject01_registered.osim, which
// is not published, the .mot has 599 rows stamped start + i/60 s (OpenSim 3.x), and our solver
// started from the .mot's coordinates converges to our own solution, 5-12% below the .mot's
// error in every frame (2.5-4% below with OpenSim 3.x's marker selection, which also tracks
// L.Bicep), so the .mot is no optimum of this problem. Hence only "never worse than
// the published solution" is asserted (ratio <= 1.001), with the marker errors OpenSim reports;
// coordinate differences are printed, not asserted.
TEST(IK, HamnerRunningSolvesWithMarkerErrorsNoWorseThanThePublishedSolution) {
  const IKSetup setup = read_ik_setup(test::data((kHamner / "Setup_IK.xml").string()));
  const Model model = read_model(test::data((kHamner / "outputReference/subject02_registered.osim").string()));
  const io::MarkerTable trc = io::read_trc(setup.marker_file);
  EXPECT_EQ(setup.time_start, 0.0);
  EXPECT_EQ(setup.time_end, 9.983);
  const Comparison c = compare_with_opensim(
      model, trc, setup, test::data((kHamner / "outputReference/ResultsIK/subject02_running_ik.mot").string()));
  EXPECT_GE(c.frames, 598u);
  EXPECT_EQ(c.unconverged, 0u);
  EXPECT_LE(c.worst_ratio, 1.001);
  EXPECT_LT(c.worst_rms_m, 0.03);

  IKSolver solver(model, trc, setup);
  EXPECT_EQ(solver.markers().size(), 37u);
  EXPECT_EQ(solver.free_coordinates().size(), 29u);
  const IKRun run = solve_range(solver, setup.time_start, setup.time_end);
  EXPECT_EQ(run.frames.size(), 600u);  // OpenSim 4.x: nearest rows to 0 and 9.983 s
  const io::Table errors = ik_errors_table(run);
  ASSERT_EQ(errors.labels, (std::vector<std::string>{"total_squared_error", "marker_error_RMS", "marker_error_max"}));
  for (Eigen::Index r = 0; r < errors.values.rows(); ++r) {
    EXPECT_NEAR(errors.values(r, 1), std::sqrt(errors.values(r, 0) / 37.0), 1e-15);
    EXPECT_LE(errors.values(r, 2), std::sqrt(errors.values(r, 0)) + 1e-15);
    EXPECT_GE(errors.values(r, 2), errors.values(r, 1) - 1e-15);
    EXPECT_GT(errors.values(r, 1), 0.005);  // real data never fits exactly
  }
  // Clamped coordinates stay inside their ranges; locked ones at their defaults.
  for (const auto& f : run.frames) {
    for (std::size_t q = 0; q < model.dof(); ++q) {
      const auto& coord = model.coordinates[q];
      const double v = f.q[static_cast<Eigen::Index>(q)];
      if (coord.locked) {
        EXPECT_EQ(v, coord.default_value) << coord.name;
      }
      if (coord.clamped) {
        EXPECT_GE(v, coord.range_min) << coord.name;
        EXPECT_LE(v, coord.range_max) << coord.name;
      }
    }
  }
}

// The Rajagopal pipeline's walk (ik_setup_walk.xml as published; the model is OpenSim 4.6's
// own Scale output, patella coordinates coupled to the knee angles, 29 free coordinates, 39
// markers) against OpenSim 4.6's IK of it (opensim-live/ik_rajagopal_walk). Regression: the
// first frame, from the default pose with the elbows at their lower bound, used to settle with
// the left arm at two bounds, 1.7 mm RMS worse than OpenSim, and warm starts carried that
// minimum up to 7.65 mm worse for 78 frames; the bound restart (ik.hpp) finds OpenSim's.
// Tolerances: every frame's RMS marker error at most 0.5 mm above OpenSim's; started from
// OpenSim's coordinates, our solver ends at our own solution (goal within 1e-9 relative), so
// both found one minimum in every frame, OpenSim stopping short of it at its accuracy 1e-5
// (its goal is 0.15-0.85 % above ours). Hence the coordinates agree only as far as OpenSim
// converged: pelvis, trunk and legs within 0.5 deg in at least 80 % of frames and 1.5 deg in all
// (we measure 85 %, 1.16 deg, the knees); the arms are not compared (pronation lies in a flat
// valley where OpenSim stops near 50 deg and the minimum is at the 90 deg bound).
TEST(IK, RajagopalWalkWithPatellaCouplersIsNeverWorseThanOpenSim) {
  const IKSetup setup = read_ik_setup(test::data("opensim-models/Pipelines/Rajagopal/IK/ik_setup_walk.xml"));
  const Model model = read_model(test::data("opensim-live/scale_rajagopal_walk/subject_scaled_walk.osim"));
  const io::MarkerTable trc = io::read_trc(setup.marker_file);
  ASSERT_EQ(model.couplers.size(), 2u);
  IKSolver solver(model, trc, setup);
  EXPECT_EQ(solver.free_coordinates().size(), 29u);
  const IKRun run = solve_range(solver, setup.time_start, setup.time_end);
  const io::Table errors = io::read_storage(test::data("opensim-live/ik_rajagopal_walk/walk_ik_marker_errors.sto"));
  const Motion reference =
      read_motion(model, test::data("opensim-live/ik_rajagopal_walk/ik_output_walk.mot"), AngleUnits::degrees);
  ASSERT_EQ(run.frames.size(), 238u);
  ASSERT_EQ(static_cast<std::size_t>(errors.values.rows()), run.frames.size());
  ASSERT_EQ(reference.frames(), run.frames.size());

  IKSolver from_opensim(model, trc, setup);
  double ours_sum = 0.0, theirs_sum = 0.0, worst_excess = -1.0, worst_basin = 0.0, worst_angle = 0.0;
  std::size_t worse = 0, restarted = 0, within_half_degree = 0;
  std::string worst_angle_at;
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    const IKFrameResult& ours = run.frames[f];
    EXPECT_NEAR(run.time[f], errors.time[f], 1e-9);
    const double theirs_rms = errors.values(static_cast<Eigen::Index>(f), 1);
    ours_sum += ours.rms_error;
    theirs_sum += theirs_rms;
    worst_excess = std::max(worst_excess, ours.rms_error - theirs_rms);
    if (ours.rms_error > theirs_rms + 0.5e-3) ++worse;
    restarted += ours.restarted ? 1 : 0;
    EXPECT_TRUE(ours.converged) << "frame " << f;

    const Eigen::VectorXd theirs_q =
        Eigen::Map<const Eigen::VectorXd>(reference.frame(f), static_cast<Eigen::Index>(model.dof()));
    const IKFrameResult refined = from_opensim.solve_frame(run.frame_index[f], theirs_q);
    worst_basin = std::max(worst_basin, std::abs(refined.goal / ours.goal - 1.0));

    double frame_worst = 0.0;
    for (std::size_t c = 0; c < model.dof(); ++c) {
      const Coordinate& coord = model.coordinates[c];
      if (coord.coupler >= 0 || coord.locked || coord.motion_type != MotionType::rotational) continue;
      const std::string& n = coord.name;
      if (n.starts_with("arm_") || n.starts_with("elbow_") || n.starts_with("pro_sup")) continue;
      const double d =
          std::abs(ours.q[static_cast<Eigen::Index>(c)] - theirs_q[static_cast<Eigen::Index>(c)]) * kRadToDeg;
      frame_worst = std::max(frame_worst, d);
      if (d > worst_angle) {
        worst_angle = d;
        worst_angle_at = fmt::format("{} at t={:.2f}", n, run.time[f]);
      }
    }
    if (frame_worst <= 0.5) ++within_half_degree;
  }
  const double frames = static_cast<double>(run.frames.size());
  std::cout << fmt::format(
      "Rajagopal walk IK: RMS mean {:.3f} mm (OpenSim {:.3f}), worst excess over OpenSim {:.3f} mm, {} frame(s) "
      "restarted; refined from OpenSim's coordinates the goal is ours to {:.1e}; pelvis, trunk and legs within 0.5 deg "
      "in {} of {} frames, worst {:.3f} deg ({}); {:.0f} frames/s\n",
      1e3 * ours_sum / frames, 1e3 * theirs_sum / frames, 1e3 * worst_excess, restarted, worst_basin,
      within_half_degree, run.frames.size(), worst_angle, worst_angle_at, frames / run.seconds);
  EXPECT_EQ(worse, 0u);
  EXPECT_LE(worst_excess, 0.5e-3);
  EXPECT_LT(ours_sum, theirs_sum);
  EXPECT_GE(restarted, 1u);
  EXPECT_LE(worst_basin, 1e-9);
  EXPECT_GE(static_cast<double>(within_half_degree), 0.8 * frames);
  EXPECT_LE(worst_angle, 1.5) << worst_angle_at;

  // The patella's coupled coordinates are written as OpenSim writes them, in radians in a
  // degrees file (OpenSim's column holds its knee angle in radians).
  const io::Table ours_table = ik_motion_table(model, run);
  const io::Table theirs_table = io::read_storage(test::data("opensim-live/ik_rajagopal_walk/ik_output_walk.mot"));
  ASSERT_EQ(ours_table.labels, theirs_table.labels);
  const auto column = [](const io::Table& t, const std::string& name) {
    return static_cast<Eigen::Index>(std::find(t.labels.begin(), t.labels.end(), name) - t.labels.begin());
  };
  for (const char* side : {"r", "l"}) {
    const std::string knee = fmt::format("knee_angle_{}", side), beta = knee + "_beta";
    for (Eigen::Index f = 0; f < ours_table.values.rows(); ++f) {
      EXPECT_NEAR(ours_table.values(f, column(ours_table, beta)),
                  ours_table.values(f, column(ours_table, knee)) / kRadToDeg, 1e-12);
      EXPECT_NEAR(theirs_table.values(f, column(theirs_table, beta)),
                  theirs_table.values(f, column(theirs_table, knee)) / kRadToDeg, 1e-7);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Objective and reported errors

TEST(IK, GoalAndErrorsFollowOpenSimsDefinitions) {
  const auto& g = gait2354();
  IKSolver solver(g.model, g.trc, g.setup);
  const auto [first, last] = solver.frame_range(g.setup.time_start, g.setup.time_end);
  const std::size_t frame = (first + last) / 2;
  const IKFrameResult r = solver.solve_frame(frame, default_coordinates(g.model));
  ASSERT_TRUE(r.converged);
  // Recompute everything from forward kinematics.
  std::vector<RigidTransform> x(g.model.bodies.size());
  std::vector<Eigen::Vector3d> p(g.model.markers.size());
  body_transforms(g.model, r.q.data(), x);
  marker_positions(g.model, x, p);
  double weighted = 0, total = 0, weight_sum = 0, max2 = 0;
  std::size_t in_use = 0;
  for (std::size_t m = 0; m < g.trc.markers.size(); ++m) {
    const std::string& name = g.trc.markers[m];
    const auto w = g.setup.marker_weights();
    const int mm = g.model.marker_index(name);
    if (!w.count(name) || mm < 0) continue;
    ++in_use;
    const Eigen::Vector3d o = g.trc.position(frame, m);
    if (!o.allFinite()) continue;
    const double e2 = (p[static_cast<std::size_t>(mm)] - o).squaredNorm();
    weighted += w.at(name) * e2;
    weight_sum += w.at(name);
    total += e2;
    max2 = std::max(max2, e2);
  }
  double tasks = 0;
  for (const auto& t : g.setup.coordinate_tasks) {
    const int c = g.model.coordinate_index(t.name);
    tasks += t.weight * std::pow(r.q[c] - g.model.coordinates[static_cast<std::size_t>(c)].default_value, 2);
  }
  EXPECT_EQ(solver.markers().size(), in_use);
  EXPECT_NEAR(r.weighted_squared_error, weighted, 1e-12 * weighted);
  EXPECT_NEAR(r.total_squared_error, total, 1e-12 * total);
  EXPECT_NEAR(r.rms_error, std::sqrt(total / static_cast<double>(in_use)), 1e-12);
  EXPECT_NEAR(r.max_error, std::sqrt(max2), 1e-12);
  EXPECT_NEAR(r.goal, weighted / (2 * weight_sum) + tasks / 2, 1e-12 * r.goal);
  ASSERT_GE(r.max_marker, 0);
  const IKMarker& worst = solver.markers()[static_cast<std::size_t>(r.max_marker)];
  EXPECT_NEAR((p[static_cast<std::size_t>(worst.model_marker)] -
               g.trc.position(frame, static_cast<std::size_t>(worst.trc_marker)))
                  .norm(),
              r.max_error, 1e-12);
  // A local minimum: moving any free coordinate either way raises the goal.
  for (const int c : solver.free_coordinates()) {
    for (const double h : {-1e-4, 1e-4}) {
      Eigen::VectorXd q = r.q;
      q[c] += h;
      EXPECT_GT(solver.evaluate(frame, q).goal, r.goal) << g.model.coordinates[static_cast<std::size_t>(c)].name;
    }
  }
}

TEST(IK, MissingMarkerIsDroppedForThatFrameLikeAZeroWeight) {
  const auto& g = gait2354();
  const std::size_t frame = 60;
  const int dropped = g.trc.marker_index("R.Heel");  // weight 10: it matters
  ASSERT_GE(dropped, 0);
  io::MarkerTable with_gap = g.trc;
  with_gap.xyz(static_cast<Eigen::Index>(frame), 3 * dropped + 1) = std::numeric_limits<double>::quiet_NaN();
  IKSetup zero_weight = g.setup;
  for (auto& t : zero_weight.marker_tasks) {
    if (t.name == "R.Heel") t.weight = 0.0;
  }
  const Eigen::VectorXd start = default_coordinates(g.model);
  IKSolver full(g.model, g.trc, g.setup), gap(g.model, with_gap, g.setup), zero(g.model, g.trc, zero_weight);
  const IKFrameResult a = full.solve_frame(frame, start);
  const IKFrameResult b = gap.solve_frame(frame, start);
  const IKFrameResult c = zero.solve_frame(frame, start);
  EXPECT_EQ(b.markers_counted, a.markers_counted - 1);
  EXPECT_EQ(c.markers_counted, a.markers_counted - 1);
  // The same objective, so the same solution ...
  EXPECT_LT((b.q - c.q).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_GT((a.q - b.q).cwiseAbs().maxCoeff(), 1e-4);  // ... which differs from the full one
  // ... but OpenSim reports a weight-0 marker's error and counts a missing one as 0.
  EXPECT_GT(c.total_squared_error, b.total_squared_error);
  EXPECT_NEAR(b.rms_error, std::sqrt(b.total_squared_error / static_cast<double>(gap.markers().size())), 1e-15);
  // The neighbouring frame is untouched.
  EXPECT_EQ(gap.solve_frame(frame + 1, start).markers_counted, a.markers_counted);
}

// ---------------------------------------------------------------------------------------------
// Locked, clamped and coupled coordinates; coordinate tasks

TEST(IK, LockedCoordinatesHoldTheirValueAndClampedOnesStayInRange) {
  const auto& g = gait2354();
  Model model = g.model;
  const int knee = model.coordinate_index("knee_angle_r");
  const int hip = model.coordinate_index("hip_flexion_r");
  model.coordinates[static_cast<std::size_t>(knee)].locked = true;
  model.coordinates[static_cast<std::size_t>(knee)].default_value = -0.3;
  auto& h = model.coordinates[static_cast<std::size_t>(hip)];
  h.clamped = true;
  h.range_min = -0.05;
  h.range_max = 0.1;  // walking flexes the hip to about 0.35 rad: the bound must bite
  IKSolver solver(model, g.trc, g.setup);
  EXPECT_EQ(solver.free_coordinates().size(), model.dof() - 1);
  IKSetup setup = g.setup;
  const IKRun run = solve_range(solver, setup.time_start, setup.time_end);
  std::size_t at_bound = 0;
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    const auto& r = run.frames[f];
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.q[knee], -0.3);
    EXPECT_GE(r.q[hip], -0.05);
    EXPECT_LE(r.q[hip], 0.1);
    if (r.q[hip] == 0.1) {
      ++at_bound;
      // At the bound the goal wants to go further out: stepping inside costs more.
      Eigen::VectorXd q = r.q;
      q[hip] -= 1e-4;
      EXPECT_GT(solver.evaluate(run.frame_index[f], q).goal, r.goal);
    }
  }
  EXPECT_GT(at_bound, 10u);
}

TEST(IK, CoupledCoordinatesFollowTheirCouplerAndSyntheticPosesAreRecovered) {
  // Rajagopal 2016: the patella's coordinates are coupled to the knee angles.
  const Model model = read_model(test::data("opensim-models/Models/Rajagopal/Rajagopal2016.osim"));
  ASSERT_EQ(model.couplers.size(), 2u);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  Eigen::VectorXd truth = default_coordinates(model);
  for (std::size_t c = 0; c < model.dof(); ++c) {
    const auto& coord = model.coordinates[c];
    if (coord.locked || coord.coupler >= 0) continue;
    double& v = truth[static_cast<Eigen::Index>(c)];
    v += coord.motion_type == MotionType::rotational ? 3 * noise(rng) : noise(rng);
    v = std::clamp(v, coord.range_min + 0.05, coord.range_max - 0.05);
  }
  const int knee = model.coordinate_index("knee_angle_r");
  truth[knee] = 1.0;  // well inside the coupler's data
  apply_couplers(model, truth);
  const io::MarkerTable trc = synthetic_trc(model, {truth});
  IKSolver solver(model, trc, IKSetup{});  // no setup: every marker, weight 1
  EXPECT_EQ(solver.markers().size(), model.markers.size());
  for (const auto& cc : model.couplers) {
    EXPECT_EQ(std::count(solver.free_coordinates().begin(), solver.free_coordinates().end(), cc.dependent), 0);
  }
  Eigen::VectorXd start = truth;
  for (std::size_t c = 0; c < model.dof(); ++c) {
    if (!model.coordinates[c].locked) start[static_cast<Eigen::Index>(c)] += 0.05;
  }
  const IKFrameResult r = solver.solve_frame(0, start);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.rms_error, 1e-9);
  // Every coordinate a marker can see is recovered (markers pin every free coordinate here but
  // the unobserved ones, which stay where they started).
  for (const auto& cc : model.couplers) {
    EXPECT_NEAR(r.q[cc.dependent], cc.scale_factor * cc.function->value(r.q[cc.independents[0]]), 1e-14);
  }
  EXPECT_NEAR(r.q[knee], 1.0, 1e-7);
}

TEST(IK, CoordinateTasksPullTowardTheirValues) {
  const auto& g = gait2354();
  const std::size_t frame = 60;
  const int knee = g.model.coordinate_index("knee_angle_r");
  IKSetup setup = g.setup;
  IKCoordinateTask manual;
  manual.name = "knee_angle_r";
  manual.weight = 1e6;
  manual.value_type = IKValueType::manual_value;
  manual.value = -0.5;
  setup.coordinate_tasks.push_back(manual);
  IKSolver solver(g.model, g.trc, setup);
  const IKFrameResult pulled = solver.solve_frame(frame, default_coordinates(g.model));
  IKSolver plain(g.model, g.trc, g.setup);
  const IKFrameResult free = plain.solve_frame(frame, default_coordinates(g.model));
  EXPECT_GT(std::abs(free.q[knee] + 0.5), 0.1);
  EXPECT_LT(std::abs(pulled.q[knee] + 0.5), 1e-4);
  EXPECT_GT(pulled.weighted_squared_error, free.weighted_squared_error);

  // from_file: the coordinates of OpenSim's result, through the quintic spline OpenSim fits.
  IKSetup from_file = g.setup;
  from_file.coordinate_file = test::data((kGait2354 / "OutputReference/subject01_walk1_ik.mot").string());
  IKCoordinateTask t;
  t.name = "hip_rotation_r";
  t.weight = 1e8;
  t.value_type = IKValueType::from_file;
  from_file.coordinate_tasks.push_back(t);
  IKSolver tracking(g.model, g.trc, from_file);
  ASSERT_EQ(tracking.coordinate_goals().back().value_type, IKValueType::from_file);
  const auto& spline = *tracking.coordinate_goals().back().reference;
  const Motion reference = read_motion(g.model, from_file.coordinate_file);
  const int hip_rot = g.model.coordinate_index("hip_rotation_r");
  for (std::size_t r = 0; r < reference.frames(); r += 10) {
    EXPECT_NEAR(spline.value(reference.time[r]), reference.q(static_cast<Eigen::Index>(r), hip_rot), 1e-6);
  }
  const IKFrameResult tracked = tracking.solve_frame(frame, default_coordinates(g.model));
  EXPECT_NEAR(tracked.q[hip_rot], spline.value(g.trc.time[frame]), 1e-5);

  // from_file without a file is refused.
  IKSetup no_file = from_file;
  no_file.coordinate_file.clear();
  EXPECT_THROW(IKSolver(g.model, g.trc, no_file), InputError);
}

// ---------------------------------------------------------------------------------------------
// Time ranges, output tables and bad input

TEST(IK, TimeRangeIsCutToTheDataAndEndsGoToTheNearestFrame) {
  const auto& g = gait2354();
  IKSolver solver(g.model, g.trc, g.setup);
  const auto [a, b] = solver.frame_range(0.4, 1.6);
  EXPECT_NEAR(g.trc.time[a], 0.4, 1e-9);
  EXPECT_NEAR(g.trc.time[b], 1.6, 1e-9);
  EXPECT_EQ(b - a, 72u);
  const auto [c, d] = solver.frame_range(0.41, 0.42);  // 0.400 | 0.417 | 0.433: nearest each
  EXPECT_EQ(c, a + 1);
  EXPECT_EQ(d, a + 1);
  const auto [e, f] = solver.frame_range(-5, 100);
  EXPECT_EQ(e, 0u);
  EXPECT_EQ(f, g.trc.frames() - 1);
  EXPECT_THROW(solver.frame_range(20, 30), InputError);
  try {
    solver.frame_range(-3, -2);
    FAIL();
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("outside the marker data"), std::string::npos) << err.what();
  }
}

TEST(IK, MotionTableIsOpenSimsFormatAndReadsBack) {
  const auto& g = gait2354();
  IKSolver solver(g.model, g.trc, g.setup);
  const IKRun run = solve_range(solver, 0.5, 0.6);
  ASSERT_EQ(run.frames.size(), 7u);
  const io::Table t = ik_motion_table(g.model, run);
  EXPECT_EQ(t.name, "Coordinates");
  ASSERT_TRUE(t.header_in_degrees.has_value());
  EXPECT_TRUE(*t.header_in_degrees);
  // OpenSim's column order (its CoordinateSet's, not osimskin's parents-first order).
  const io::Table opensim =
      io::read_storage(test::data((kGait2354 / "OutputReference/subject01_walk1_ik.mot").string()));
  EXPECT_EQ(t.labels, opensim.labels);
  const Model hamner = read_model(test::data((kHamner / "outputReference/subject02_registered.osim").string()));
  const io::Table hamner_opensim =
      io::read_storage(test::data((kHamner / "outputReference/ResultsIK/subject02_running_ik.mot").string()));
  std::vector<std::string> hamner_labels;
  for (const int c : opensim_coordinate_order(hamner))
    hamner_labels.push_back(hamner.coordinates[static_cast<std::size_t>(c)].name);
  EXPECT_EQ(hamner_labels, hamner_opensim.labels);
  // A model without a file keeps its own order.
  Model in_memory = g.model;
  in_memory.file.clear();
  const std::vector<int> own = opensim_coordinate_order(in_memory);
  for (std::size_t c = 0; c < own.size(); ++c) EXPECT_EQ(own[c], static_cast<int>(c));
  const auto dir = test::scratch_dir("ik_motion_table");
  io::write_storage(dir / "out.mot", t);
  io::write_storage(dir / "errors.sto", ik_errors_table(run));
  const Motion back = read_motion(g.model, dir / "out.mot");
  EXPECT_TRUE(back.in_degrees);
  ASSERT_EQ(back.frames(), run.frames.size());
  for (std::size_t f = 0; f < back.frames(); ++f) {
    EXPECT_EQ(back.time[f], run.time[f]);
    for (std::size_t c = 0; c < g.model.dof(); ++c) {
      EXPECT_NEAR(back.q(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c)),
                  run.frames[f].q[static_cast<Eigen::Index>(c)], 1e-12);
    }
  }
  const io::Table errors = io::read_storage(dir / "errors.sto");
  EXPECT_EQ(errors.labels.size(), 3u);
  EXPECT_EQ(errors.rows(), run.frames.size());
}

TEST(IK, BadInputIsRefusedClearly) {
  const auto& g = gait2354();
  // No marker in common.
  io::MarkerTable renamed = g.trc;
  for (auto& m : renamed.markers) m = "X" + m;
  try {
    IKSolver s(g.model, renamed, g.setup);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no marker"), std::string::npos) << e.what();
  }
  // Every marker missing in one frame.
  io::MarkerTable holes = g.trc;
  holes.xyz.row(50).setConstant(std::numeric_limits<double>::quiet_NaN());
  IKSolver s(g.model, holes, g.setup);
  try {
    s.solve_frame(50, default_coordinates(g.model));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame 51"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(s.solve_frame(49, default_coordinates(g.model)));
  // A coordinate task for a coordinate the model lacks.
  IKSetup bad = g.setup;
  bad.coordinate_tasks.push_back({"no_such_coordinate", true, 1.0, IKValueType::default_value, 0.0});
  EXPECT_THROW(IKSolver(g.model, g.trc, bad), InputError);
}

// ---------------------------------------------------------------------------------------------
// Setup files

TEST(IKSetup, ReadsOpenSimsGait2354Setup) {
  const IKSetup& s = gait2354().setup;
  EXPECT_EQ(s.name, "subject01");
  EXPECT_EQ(s.marker_file.filename(), "subject01_walk1.trc");
  EXPECT_TRUE(fs::exists(s.marker_file));
  EXPECT_EQ(s.model_file.filename(), "subject01_simbody.osim");
  EXPECT_TRUE(s.coordinate_file.empty());
  EXPECT_EQ(s.time_start, 0.4);
  EXPECT_EQ(s.time_end, 1.6);
  EXPECT_EQ(s.accuracy, 1e-5);
  EXPECT_EQ(s.marker_tasks.size(), 31u);
  ASSERT_EQ(s.coordinate_tasks.size(), 4u);
  EXPECT_EQ(s.coordinate_tasks[0].name, "subtalar_angle_r");
  EXPECT_EQ(s.coordinate_tasks[0].weight, 1000.0);
  EXPECT_EQ(s.coordinate_tasks[0].value_type, IKValueType::default_value);
  const auto w = s.marker_weights();
  EXPECT_EQ(w.at("R.ASIS"), 10.0);
  EXPECT_EQ(w.at("Top.Head"), 0.1);
  EXPECT_EQ(w.at("R.Acromium"), 0.5);
  EXPECT_EQ(ik_marker_errors_file(s).filename(), "subject01_ik_marker_errors.sto");
  // constraint_weight 20 is reported as ignored (OpenSim's IK enforces constraints strictly).
  EXPECT_EQ(s.warnings.size(), 1u);
}

TEST(IKSetup, ResolvesFilesAgainstTheSetupAndReadsATaskSetFile) {
  const auto dir = test::scratch_dir("ik_setup");
  fs::create_directories(dir / "sub");
  std::ofstream(dir / "sub" / "tasks.xml") << R"(<?xml version="1.0"?>
<OpenSimDocument Version="40000"><IKTaskSet name="t"><objects>
  <IKMarkerTask name="A"><apply>true</apply><weight>2</weight></IKMarkerTask>
  <IKMarkerTask name="B"><apply>false</apply><weight>3</weight></IKMarkerTask>
  <IKCoordinateTask name="knee"><weight>5</weight><value_type>manual_value</value_type><value>0.25</value></IKCoordinateTask>
</objects></IKTaskSet></OpenSimDocument>)";
  std::ofstream(dir / "sub" / "setup.xml") << R"(<?xml version="1.0"?>
<OpenSimDocument Version="40000"><InverseKinematicsTool name="trial">
  <model_file>Unassigned</model_file>
  <marker_file> ..\data\walk.trc </marker_file>
  <coordinate_file>q.mot</coordinate_file>
  <results_directory>results</results_directory>
  <output_motion_file>/abs/out.mot</output_motion_file>
  <time_range>1 2.5</time_range>
  <IKTaskSet file="tasks.xml"/>
</InverseKinematicsTool></OpenSimDocument>)";
  const IKSetup s = read_ik_setup(dir / "sub" / "setup.xml");
  EXPECT_TRUE(s.model_file.empty());
  EXPECT_EQ(s.marker_file, (dir / "data" / "walk.trc").lexically_normal());
  EXPECT_EQ(s.coordinate_file, (dir / "sub" / "q.mot").lexically_normal());
  EXPECT_EQ(s.output_motion_file, fs::path("/abs/out.mot"));
  EXPECT_EQ(ik_marker_errors_file(s), (dir / "sub" / "results" / "trial_ik_marker_errors.sto").lexically_normal());
  EXPECT_EQ(s.time_start, 1.0);
  EXPECT_EQ(s.time_end, 2.5);
  EXPECT_EQ(s.accuracy, 1e-5);  // OpenSim's default
  ASSERT_EQ(s.marker_tasks.size(), 2u);
  EXPECT_FALSE(s.marker_tasks[1].apply);
  EXPECT_EQ(s.marker_weights().size(), 1u);  // only applied tasks
  ASSERT_EQ(s.coordinate_tasks.size(), 1u);
  EXPECT_EQ(s.coordinate_tasks[0].value_type, IKValueType::manual_value);
  EXPECT_EQ(s.coordinate_tasks[0].value, 0.25);
  EXPECT_TRUE(s.coordinate_tasks[0].apply);
}

// OpenSim takes a tool's element by position (XMLDocument::getRootDataElement), so its own IK
// test's setup, which spells it <InverseKinemtaticsTool>, runs: the gait2354 setup so spelt
// reads exactly as the original, with one warning naming both spellings; so does one without
// the <OpenSimDocument> wrapper (pre-1.6), and a task set file whose element is misnamed.
TEST(IKSetup, TheToolElementIsTakenByPositionAsOpenSimDoes) {
  const auto original_file = test::data((kGait2354 / "subject01_Setup_IK.xml").string());
  std::ifstream in(original_file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto replaced = [](std::string s, const std::string& from, const std::string& to) {
    for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
      s.replace(at, from.size(), to);
    return s;
  };
  const std::string misspelt = replaced(text, "InverseKinematicsTool", "InverseKinemtaticsTool");
  ASSERT_NE(misspelt, text);
  const auto dir = test::scratch_dir("ik_setup_by_position");
  std::ofstream(dir / "misspelt.xml") << misspelt;
  // File names resolve against each setup's own folder, so only their names are compared.
  const IKSetup original = read_ik_setup(original_file);
  IKSetup s = read_ik_setup(dir / "misspelt.xml");
  EXPECT_EQ(s.name, original.name);
  EXPECT_EQ(s.marker_file.filename(), original.marker_file.filename());
  EXPECT_EQ(s.time_start, original.time_start);
  EXPECT_EQ(s.time_end, original.time_end);
  EXPECT_EQ(s.marker_weights(), original.marker_weights());
  EXPECT_EQ(s.coordinate_tasks.size(), original.coordinate_tasks.size());
  std::size_t named = 0;
  for (const auto& w : s.warnings) {
    named += w.find("<InverseKinemtaticsTool>") != std::string::npos &&
             w.find("<InverseKinematicsTool>") != std::string::npos && w.find("misspelt.xml") != std::string::npos &&
             w.find("line ") != std::string::npos;
  }
  EXPECT_EQ(named, 1u);

  std::ofstream(dir / "tasks.xml")
      << "<OpenSimDocument Version=\"30000\"><IKTaskSets name=\"t\"><objects>"
         "<IKMarkerTask name=\"A\"><weight>2</weight></IKMarkerTask></objects></IKTaskSets>"
         "</OpenSimDocument>";
  std::ofstream(dir / "bare.xml") << "<InverseKinemtaticsTool name=\"bare\"><time_range>0 1</time_range>"
                                     "<IKTaskSet file=\"tasks.xml\"/></InverseKinemtaticsTool>";
  s = read_ik_setup(dir / "bare.xml");
  EXPECT_EQ(s.name, "bare");
  EXPECT_EQ(s.time_end, 1.0);
  EXPECT_EQ(s.marker_weights(), (std::map<std::string, double>{{"A", 2.0}}));
  EXPECT_EQ(s.warnings.size(), 2u);
}

TEST(IKSetup, MalformedSetupsNameTheElement) {
  const auto dir = test::scratch_dir("ik_setup_bad");
  auto expect_refused = [&](const std::string& body, const std::string& expected) {
    const auto file = dir / "setup.xml";
    std::ofstream(file) << "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\">\n"
                        << body << "\n</OpenSimDocument>\n";
    try {
      read_ik_setup(file);
      ADD_FAILURE() << "accepted: " << body;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("setup.xml"), std::string::npos) << what;
      EXPECT_NE(what.find(expected), std::string::npos) << what;
    }
  };
  expect_refused("<ScaleTool name=\"x\"/>", "InverseKinematicsTool");
  expect_refused("<InverseKinematicsTool><time_range>1</time_range></InverseKinematicsTool>", "time_range");
  expect_refused("<InverseKinematicsTool><time_range>2 1</time_range></InverseKinematicsTool>", "time_range");
  expect_refused("<InverseKinematicsTool><accuracy>fast</accuracy></InverseKinematicsTool>", "accuracy");
  expect_refused(
      "<InverseKinematicsTool><IKTaskSet><objects><IKMarkerTask name=\"A\"><weight>heavy</weight></IKMarkerTask>"
      "</objects></IKTaskSet></InverseKinematicsTool>",
      "weight");
  expect_refused(
      "<InverseKinematicsTool><IKTaskSet><objects><IKMarkerTask name=\"A\"><apply>perhaps</apply></IKMarkerTask>"
      "</objects></IKTaskSet></InverseKinematicsTool>",
      "apply");
  expect_refused(
      "<InverseKinematicsTool><IKTaskSet><objects><IKCoordinateTask name=\"q\"><value_type>guess</value_type>"
      "</IKCoordinateTask></objects></IKTaskSet></InverseKinematicsTool>",
      "value_type");
  expect_refused(
      "<InverseKinematicsTool><IKTaskSet><objects><IKOrientationTask name=\"q\"/></objects></IKTaskSet>"
      "</InverseKinematicsTool>",
      "IKOrientationTask");
  expect_refused(
      "<InverseKinematicsTool><IKTaskSet><objects><IKMarkerTask><weight>1</weight></IKMarkerTask></objects>"
      "</IKTaskSet></InverseKinematicsTool>",
      "name");
}

}  // namespace
}  // namespace osimskin::osim
