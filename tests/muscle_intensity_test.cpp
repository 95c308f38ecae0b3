// Muscle intensity (eq. 5) end to end on real data: the gait2392 walk of the OpenSim "Estimating
// Joint Reaction Loads" tutorial with its Static Optimization activations, on the MakeHuman skin
// fitted to the model. Where a muscle's area of influence holds the skin alone, the skin must
// show exactly that muscle's activity; and the calf must light up in stance, not in swing.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "osimskin/fit/fit.hpp"
#include "osimskin/muscle/activations.hpp"
#include "osimskin/muscle/areas.hpp"
#include "osimskin/muscle/colour.hpp"
#include "osimskin/muscle/intensity.hpp"
#include "osimskin/osim/kinematics.hpp"
#include "osimskin/osim/motion.hpp"
#include "support/gait2392_walk.hpp"
#include "support/test_data.hpp"

namespace osimskin::muscle {
namespace {

const char* const kDir = "opensim-models/Tutorials/Estimating_Joint_Reaction_Loads/";

struct Walk {
  osim::Model model;
  fit::FittedBody body;
  osim::Motion motion;
  Activations activations;
  ResampledActivations a;  // on the motion's frames
};

const Walk& walk() {
  static const Walk w = [] {
    Walk k;
    const test::FittedWalk& fitted = test::fitted_gait2392_walk();
    k.model = fitted.model;
    k.body = fitted.body;
    k.motion = fitted.motion;
    k.activations = read_activations(
        k.model, test::data(std::string(kDir) +
                            "OutputReference/ResultsStaticOptimization/subject01_StaticOptimization_activation.sto"));
    k.a = resample_activations(k.activations, k.motion.time);
    return k;
  }();
  return w;
}

// Per muscle, the vertices of its area that no other muscle's area holds, and their weights.
struct Exclusive {
  std::vector<int> vertices;
  double mean_weight = 0.0;
};

std::vector<Exclusive> exclusive_parts(const std::vector<MuscleArea>& areas, std::size_t vertex_count) {
  std::vector<int> holders(vertex_count, 0);
  for (const auto& area : areas) {
    for (int v : area.vertices) ++holders[static_cast<std::size_t>(v)];
  }
  std::vector<Exclusive> out(areas.size());
  for (std::size_t m = 0; m < areas.size(); ++m) {
    double sum = 0.0;
    for (std::size_t k = 0; k < areas[m].vertices.size(); ++k) {
      const int v = areas[m].vertices[k];
      if (holders[static_cast<std::size_t>(v)] != 1) continue;
      out[m].vertices.push_back(v);
      sum += areas[m].weights[k];
    }
    if (!out[m].vertices.empty()) out[m].mean_weight = sum / static_cast<double>(out[m].vertices.size());
  }
  return out;
}

double correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const auto n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    mx += x[k] / n;
    my += y[k] / n;
  }
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
    syy += (y[k] - my) * (y[k] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

double stddev(const std::vector<double>& x) {
  double m = 0, s = 0;
  for (double v : x) m += v / static_cast<double>(x.size());
  for (double v : x) s += (v - m) * (v - m) / static_cast<double>(x.size());
  return std::sqrt(s);
}

// Over every frame of the walk: the mean intensity on each muscle's exclusive part is
// a_F(t) Fmax_F / C_maxMeasure times the part's mean weight (relative 1e-6, plus 1e-9 absolute
// for frames where the muscle rests), and so correlates with a_F(t) (> 0.999 where a_F varies,
// standard deviation over the frames > 1e-3).
void check_exclusive_parts(const AreaOptions& area_options, std::size_t min_checked) {
  const Walk& w = walk();
  const auto areas = muscle_areas(w.model, w.body, area_options);
  const std::size_t nv = w.body.vertex_count(), nm = w.model.muscles.size();
  const SkinInfluence influence = skin_influence(w.model, areas, nv);
  const auto parts = exclusive_parts(areas, nv);
  const IntensityOptions options;
  ASSERT_EQ(w.a.a.rows(), static_cast<Eigen::Index>(w.motion.frames()));
  ASSERT_EQ(w.a.a.cols(), static_cast<Eigen::Index>(nm));

  const std::size_t frames = w.motion.frames();
  std::vector<std::vector<double>> mean_i(nm, std::vector<double>(frames)), act(nm, std::vector<double>(frames));
  std::vector<float> intensity(nv);
  std::vector<double> a_row(nm);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < nm; ++m) a_row[m] = w.a.a(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(m));
    skin_intensity(influence, a_row, options, intensity);
    for (std::size_t m = 0; m < nm; ++m) {
      act[m][f] = a_row[m];
      if (parts[m].vertices.empty()) continue;
      double s = 0.0;
      for (int v : parts[m].vertices) s += intensity[static_cast<std::size_t>(v)];
      mean_i[m][f] = s / static_cast<double>(parts[m].vertices.size());
    }
  }

  std::vector<std::string> without;
  std::size_t checked = 0, correlated = 0;
  double worst_rel = 0.0, worst_corr = 1.0;
  for (std::size_t m = 0; m < nm; ++m) {
    const auto& name = w.model.muscles[m].name;
    if (parts[m].vertices.empty()) {
      without.push_back(name);
      continue;
    }
    ++checked;
    const double scale = w.model.muscles[m].max_isometric_force / options.max_measure * parts[m].mean_weight;
    for (std::size_t f = 0; f < frames; ++f) {
      const double expected = act[m][f] * scale;
      ASSERT_NEAR(mean_i[m][f], expected, 1e-6 * expected + 1e-9) << name << " frame " << f;
      if (expected > 1e-6) worst_rel = std::max(worst_rel, std::abs(mean_i[m][f] - expected) / expected);
    }
    if (stddev(act[m]) > 1e-3) {
      const double r = correlation(mean_i[m], act[m]);
      EXPECT_GT(r, 0.999) << name;
      worst_corr = std::min(worst_corr, r);
      ++correlated;
    }
  }
  std::string list;
  for (const auto& n : without) list += (list.empty() ? "" : ", ") + n;
  std::cout << (area_options.falloff ? "falloff" : "hard") << " areas, C_maxDist " << area_options.max_distance
            << " m: " << checked << " of " << nm << " muscles with an exclusive part, " << correlated
            << " with varying activation, worst relative error " << worst_rel << ", worst correlation " << worst_corr
            << "; without an exclusive part (" << without.size() << "): " << list << "\n";
  // Not a small minority: with the paper's 8 cm areas the thigh, hip and calf are covered by
  // several muscles everywhere (the three calf muscles have no skin of their own), so only about a
  // fifth of the muscles can be checked this way (18-22 at 8 cm, depending on the fitted skin's
  // shape: 22 before the skin was refined onto the markers, 18 since). min_checked guards that
  // count.
  EXPECT_GE(checked, min_checked) << list;
  EXPECT_GE(correlated, checked * 3 / 4);
}

TEST(MuscleIntensityWalk, ExclusivePartsShowExactlyTheirMuscle) { check_exclusive_parts({}, 16); }

TEST(MuscleIntensityWalk, ExclusivePartsShowExactlyTheirMuscleWithFalloff) {
  AreaOptions o;
  o.falloff = true;
  check_exclusive_parts(o, 16);
}

// Half the paper's C_maxDist: more muscles have skin of their own.
TEST(MuscleIntensityWalk, ExclusivePartsShowExactlyTheirMuscleWithSmallAreas) {
  AreaOptions o;
  o.max_distance = 0.04;
  check_exclusive_parts(o, 30);
}

std::size_t frame_at(const osim::Motion& motion, double t) {
  const auto it = std::min_element(motion.time.begin(), motion.time.end(),
                                   [t](double x, double y) { return std::abs(x - t) < std::abs(y - t); });
  return static_cast<std::size_t>(it - motion.time.begin());
}

// The calf in stance and in swing. This walk is on a treadmill (pelvis_tx stays near 0.6 m), so
// a foot on the ground moves backward with the belt (about -1.1 m/s) and a swinging foot forward.
// The right foot lands at about 0.7 s (early stance at 0.8 s: the calf is quiet, tibialis
// anterior works), pushes off at about 1.3 s (late stance: the calf's peak) and swings from about
// 1.45 to 1.8 s. So the test compares late stance, 1.3 s, with mid swing, 1.55 s.
TEST(MuscleIntensityWalk, CalfShowsMoreActivityInStanceThanInSwing) {
  const Walk& w = walk();
  const std::size_t stance = frame_at(w.motion, 1.3), swing = frame_at(w.motion, 1.55);
  // The data first: the right toes (toes_r origin) on the belt in stance, forward and up in swing
  // (velocity by central differences over +-10 ms; heights in the model's ground frame).
  const int toes = w.model.body_index("toes_r");
  ASSERT_GE(toes, 0);
  const auto toe = [&](std::size_t f) {
    const Eigen::VectorXd q = w.motion.q.row(static_cast<Eigen::Index>(f)).transpose();
    return osim::body_transforms(w.model, q)[static_cast<std::size_t>(toes)].translation;
  };
  const auto toe_vx = [&](std::size_t f) {
    return (toe(f + 10) - toe(f - 10)).x() / (w.motion.time[f + 10] - w.motion.time[f - 10]);
  };
  std::cout << "right toes at 1.3 s: forward speed " << toe_vx(stance) << " m/s, height " << toe(stance).y()
            << " m; at 1.55 s: " << toe_vx(swing) << " m/s, " << toe(swing).y() << " m\n";
  EXPECT_LT(toe_vx(stance), -0.5);  // carried back by the belt
  EXPECT_LT(toe(stance).y(), 0.07);
  EXPECT_GT(toe_vx(swing), 1.5);  // swinging forward
  EXPECT_GT(toe(swing).y(), 0.1);

  const char* calf[] = {"soleus_r", "med_gas_r", "lat_gas_r"};
  double a_stance = 0, a_swing = 0;
  for (const char* n : calf) {
    const int m = w.model.muscle_index(n);
    ASSERT_GE(m, 0) << n;
    const double s = w.a.a(static_cast<Eigen::Index>(stance), m), g = w.a.a(static_cast<Eigen::Index>(swing), m);
    std::cout << n << ": activation " << s << " in stance, " << g << " in swing\n";
    a_stance += s;
    a_swing += g;
  }
  ASSERT_GT(a_stance, 2.0 * a_swing) << "the activations themselves do not show the calf working in stance";

  // The skin: mean intensity over the calf muscles' areas (where they overlap each other and
  // deeper muscles, all counted), and over the part of them no other muscle holds.
  const auto areas = muscle_areas(w.model, w.body);
  const SkinInfluence influence = skin_influence(w.model, areas, w.body.vertex_count());
  const auto parts = exclusive_parts(areas, w.body.vertex_count());
  std::vector<int> calf_area, calf_exclusive;
  for (const char* n : calf) {
    const auto m = static_cast<std::size_t>(w.model.muscle_index(n));
    calf_area.insert(calf_area.end(), areas[m].vertices.begin(), areas[m].vertices.end());
    calf_exclusive.insert(calf_exclusive.end(), parts[m].vertices.begin(), parts[m].vertices.end());
  }
  std::sort(calf_area.begin(), calf_area.end());
  calf_area.erase(std::unique(calf_area.begin(), calf_area.end()), calf_area.end());
  std::vector<float> intensity(w.body.vertex_count());
  const auto mean_at = [&](std::size_t f, const std::vector<int>& vertices) {
    std::vector<double> row(w.model.muscles.size());
    for (std::size_t m = 0; m < row.size(); ++m)
      row[m] = w.a.a(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(m));
    skin_intensity(influence, row, {}, intensity);
    double s = 0;
    for (int v : vertices) s += intensity[static_cast<std::size_t>(v)];
    return s / static_cast<double>(vertices.size());
  };
  ASSERT_GT(calf_area.size(), 50u);
  const double i_stance = mean_at(stance, calf_area), i_swing = mean_at(swing, calf_area);
  std::cout << "calf area (" << calf_area.size() << " vertices): mean intensity " << i_stance << " in stance, "
            << i_swing << " in swing\n";
  EXPECT_GT(i_stance, 2.0 * i_swing);
  if (!calf_exclusive.empty()) {
    const double e_stance = mean_at(stance, calf_exclusive), e_swing = mean_at(swing, calf_exclusive);
    std::cout << "calf exclusive part (" << calf_exclusive.size() << " vertices): " << e_stance << " in stance, "
              << e_swing << " in swing\n";
    EXPECT_GT(e_stance, 2.0 * e_swing);
  }

  // And the colours: the calf is darker (heat map) in stance.
  std::vector<float> rgb(3 * w.body.vertex_count());
  mean_at(stance, calf_area);
  skin_colours(intensity, ColourOptions{}, rgb);
  double green_stance = 0;
  for (int v : calf_area) green_stance += rgb[3 * static_cast<std::size_t>(v) + 1];  // green falls as heat darkens
  mean_at(swing, calf_area);
  skin_colours(intensity, ColourOptions{}, rgb);
  double green_swing = 0;
  for (int v : calf_area) green_swing += rgb[3 * static_cast<std::size_t>(v) + 1];
  EXPECT_LT(green_stance, green_swing);
}

}  // namespace
}  // namespace osimskin::muscle
