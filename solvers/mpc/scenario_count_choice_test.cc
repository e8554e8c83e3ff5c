#include "solvers/mpc/scenario_count_choice.h"

#include <cmath>

#include <gtest/gtest.h>

namespace drc {
namespace {

TEST(ScenarioCountChoice, CountIsTakenAsGiven) {
  ScenarioCountChoice choice;
  choice.count = 34;
  EXPECT_EQ(*ChooseScenarioCount(choice, 2), 34);
}

TEST(ScenarioCountChoice, LevelAndBetaGoThroughTheBound) {
  ScenarioCountChoice choice;
  choice.level = 0.85;
  choice.beta = 0.15;
  // 2 / 0.15 * (ln 2 - ln 0.15) = 34.537 -> 35 with d = n = 2.
  EXPECT_EQ(*ChooseScenarioCount(choice, 2), 35);
  // d = 4: 2 / 0.15 * (3 ln 2 - ln 0.15) = 53.02 -> 54.
  EXPECT_EQ(*ChooseScenarioCount(choice, 4), 54);
  choice.dimension = 1;  // -ln(0.15) * 2 / 0.15 = 25.30 -> 26
  EXPECT_EQ(*ChooseScenarioCount(choice, 4), static_cast<int>(std::ceil(-std::log(0.15) * 2 / 0.15)));
  choice.dimension = 0;
  choice.bound = ScenarioBoundKind::kExact;
  // The binomial tail at N = 22: 0.85^22 + 22 * 0.15 * 0.85^21 = 0.1367 <= 0.15,
  // and at N = 21: 0.85^21 + 21 * 0.15 * 0.85^20 = 0.1550 > 0.15.
  EXPECT_EQ(*ChooseScenarioCount(choice, 2), 22);
}

TEST(ScenarioCountChoice, BadChoicesNameTheirField) {
  ScenarioCountChoice none;
  EXPECT_EQ(ChooseScenarioCount(none, 2).status().field(), "/scenarios");
  ScenarioCountChoice both;
  both.count = 3;
  both.level = 0.9;
  EXPECT_EQ(ChooseScenarioCount(both, 2).status().field(), "/scenarios");
  ScenarioCountChoice zero;
  zero.count = 0;
  EXPECT_EQ(ChooseScenarioCount(zero, 2).status().field(), "/scenarios/count");
  ScenarioCountChoice half;
  half.level = 0.9;
  EXPECT_EQ(ChooseScenarioCount(half, 2).status().field(), "/scenarios/beta");
  half.beta = 1.5;
  EXPECT_EQ(ChooseScenarioCount(half, 2).status().field(), "/scenarios/beta");
  half.beta = 0.1;
  half.level = 1.0;
  EXPECT_EQ(ChooseScenarioCount(half, 2).status().field(), "/scenarios/level");
  half.level = 1 - 1e-9;  // needs about 4.6e10 scenarios
  EXPECT_FALSE(ChooseScenarioCount(half, 2).ok());
}

}  // namespace
}  // namespace drc
