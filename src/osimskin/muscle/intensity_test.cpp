// Eq. 5 on hand-built cases, and the --muscles selection.
#include <cmath>

#include <gtest/gtest.h>

#include "osimskin/core/error.hpp"
#include "osimskin/muscle/intensity.hpp"

namespace osimskin::muscle {
namespace {

osim::Model two_muscles() {
  osim::Model m;
  m.name = "two";
  osim::Muscle a, b;
  a.name = "soleus_r";
  a.max_isometric_force = 2800.0;
  b.name = "gasmed_r";
  b.max_isometric_force = 1400.0;
  m.muscles = {a, b};
  return m;
}

// Three vertices: 0 only in soleus (weight 1), 1 in both (0.5 and 1), 2 in neither.
std::vector<MuscleArea> two_areas() {
  MuscleArea sol, gas;
  sol.vertices = {0, 1};
  sol.weights = {1.0f, 0.5f};
  gas.vertices = {1};
  gas.weights = {1.0f};
  return {sol, gas};
}

TEST(MuscleIntensity, InfluenceIsCsrPerVertex) {
  const auto model = two_muscles();
  const SkinInfluence s = skin_influence(model, two_areas(), 3);
  EXPECT_EQ(s.offsets, (std::vector<int>{0, 1, 3, 3}));
  EXPECT_EQ(s.muscles, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(s.weights, (std::vector<float>{1.0f, 0.5f, 1.0f}));
  EXPECT_EQ(s.max_force, (std::vector<double>{2800.0, 1400.0}));
  EXPECT_EQ(s.shown, (std::vector<bool>{true, true}));
  EXPECT_THROW(skin_influence(model, two_areas(), 1), std::invalid_argument);  // vertex 1 out of range
  EXPECT_THROW(skin_influence(model, {two_areas()[0]}, 3), std::invalid_argument);
}

TEST(MuscleIntensity, Eq5SumsWeightedForcesOverC) {
  const auto model = two_muscles();
  const SkinInfluence s = skin_influence(model, two_areas(), 3);
  const std::vector<double> a{0.5, 0.25};
  std::vector<float> i(3, -1.0f);
  skin_intensity(s, a, {}, i);
  // i = sum w a Fmax / 14 000 N; tolerance: float output, 1e-7 absolute.
  EXPECT_NEAR(i[0], 0.5 * 2800.0 / 14000.0, 1e-7);                                // 0.1
  EXPECT_NEAR(i[1], (0.5 * 0.5 * 2800.0 + 1.0 * 0.25 * 1400.0) / 14000.0, 1e-7);  // 0.075
  EXPECT_EQ(i[2], 0.0f);
  IntensityOptions o;
  o.max_measure = 1400.0;
  skin_intensity(s, a, o, i);
  EXPECT_NEAR(i[0], 1.0, 1e-6);
  EXPECT_NEAR(i[1], 0.75, 1e-6);
}

TEST(MuscleIntensity, ActivationScaleTakesTheMostActiveMuscle) {
  const auto model = two_muscles();
  const SkinInfluence s = skin_influence(model, two_areas(), 3);
  std::vector<float> i(3);
  IntensityOptions o;
  o.scale = IntensityScale::activation;
  skin_intensity(s, std::vector<double>{0.8, 0.3}, o, i);
  EXPECT_NEAR(i[0], 0.8, 1e-7);
  EXPECT_NEAR(i[1], 0.4, 1e-7);  // max(0.5 * 0.8, 1 * 0.3), not their sum
  EXPECT_EQ(i[2], 0.0f);
  skin_intensity(s, std::vector<double>{1.0, 1.0}, o, i);
  EXPECT_LE(i[1], 1.0f);  // stays in [0, 1] where muscles overlap
}

TEST(MuscleIntensity, HiddenMusclesGiveNothing) {
  const auto model = two_muscles();
  const SkinInfluence s = skin_influence(model, two_areas(), 3, {false, true});
  std::vector<float> i(3);
  skin_intensity(s, std::vector<double>{1.0, 1.0}, {}, i);
  EXPECT_EQ(i[0], 0.0f);
  EXPECT_NEAR(i[1], 1400.0 / 14000.0, 1e-7);
}

TEST(MuscleIntensity, BadOptionsAndSizesAreRefused) {
  const auto model = two_muscles();
  const SkinInfluence s = skin_influence(model, two_areas(), 3);
  std::vector<float> i(3);
  IntensityOptions o;
  o.max_measure = 0.0;
  EXPECT_THROW(skin_intensity(s, std::vector<double>{0, 0}, o, i), InputError);
  EXPECT_THROW(skin_intensity(s, std::vector<double>{0}, {}, i), std::invalid_argument);
  std::vector<float> short_out(2);
  EXPECT_THROW(skin_intensity(s, std::vector<double>{0, 0}, {}, short_out), std::invalid_argument);
}

osim::Model leg_muscles() {
  osim::Model m;
  m.name = "leg";
  for (const char* n : {"soleus_r", "gasmed_r", "gaslat_r", "soleus_l", "tib_ant_r"}) {
    osim::Muscle x;
    x.name = n;
    m.muscles.push_back(x);
  }
  return m;
}

TEST(MuscleSelection, NamesAndPatterns) {
  const auto m = leg_muscles();
  EXPECT_EQ(select_muscles(m, "soleus_r"), (std::vector<bool>{true, false, false, false, false}));
  EXPECT_EQ(select_muscles(m, " soleus_r , tib_ant_r,"), (std::vector<bool>{true, false, false, false, true}));
  EXPECT_EQ(select_muscles(m, "gas*_r"), (std::vector<bool>{false, true, true, false, false}));
  EXPECT_EQ(select_muscles(m, "*_l"), (std::vector<bool>{false, false, false, true, false}));
  EXPECT_EQ(select_muscles(m, "*"), (std::vector<bool>(5, true)));
}

std::string error_of(const osim::Model& m, std::string_view list) {
  try {
    select_muscles(m, list);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "");
    EXPECT_EQ(e.where(), "muscle list");
    return e.message();
  }
  ADD_FAILURE() << "no InputError for '" << list << "'";
  return {};
}

TEST(MuscleSelection, UnknownNamesAreRefusedWithSuggestions) {
  const auto m = leg_muscles();
  const std::string typo = error_of(m, "soleus_r,solues_r");
  EXPECT_NE(typo.find("'solues_r'"), std::string::npos) << typo;
  EXPECT_NE(typo.find("did you mean soleus_r"), std::string::npos) << typo;
  const std::string stem = error_of(m, "gasmed");  // the side suffix forgotten
  EXPECT_NE(stem.find("gasmed_r"), std::string::npos) << stem;
  const std::string far = error_of(m, "biceps");
  EXPECT_NE(far.find("'biceps'"), std::string::npos) << far;
  EXPECT_NE(far.find("5 muscles"), std::string::npos) << far;
  EXPECT_NE(error_of(m, "*_x").find("'*_x'"), std::string::npos);
  EXPECT_NE(error_of(m, " , ").find("comma-separated"), std::string::npos);
  EXPECT_NE(error_of(m, "").find("comma-separated"), std::string::npos);
}

}  // namespace
}  // namespace osimskin::muscle
