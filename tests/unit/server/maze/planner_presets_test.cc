// Tests of the maze planner's named settings (server/maze/planner_presets.h).
#include "server/maze/planner_presets.h"

#include <gtest/gtest.h>

#include <set>

namespace trajlib::maze {
namespace {

TEST(PlannerPresetsTest, TheThesisPresetIsTheThesisAStar) {
  auto thesis = FindPlannerPreset("thesis");
  ASSERT_TRUE(thesis.ok()) << thesis.status().ToString();
  const AStarParams defaults;
  EXPECT_EQ(thesis->astar.hole_cost, defaults.hole_cost);
  EXPECT_EQ(thesis->astar.hole_cost_speed, 0.0);
  EXPECT_FALSE(thesis->astar.hole_heuristic);
  EXPECT_EQ(thesis->astar.heuristic_weight, 15.0);
  EXPECT_EQ(thesis->plan_time_s, 10.0);
}

TEST(PlannerPresetsTest, EveryPresetIsValidAndNamedOnce) {
  std::set<std::string> names;
  for (const PlannerPreset& p : PlannerPresets()) {
    EXPECT_TRUE(names.insert(p.name).second) << p.name;
    EXPECT_TRUE(p.astar.Validate().ok()) << p.name << ": " << p.astar.Validate().ToString();
    EXPECT_GT(p.plan_time_s, 0.0) << p.name;
    EXPECT_FALSE(p.description.empty()) << p.name;
  }
  EXPECT_TRUE(names.count(DefaultPlannerPreset().name));
}

TEST(PlannerPresetsTest, AnUnknownNameIsRefusedNamingTheKnownOnes) {
  auto p = FindPlannerPreset("fast");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), StatusCode::kNotFound);
  EXPECT_NE(p.status().message().find("thesis"), std::string::npos) << p.status().message();
  EXPECT_NE(p.status().message().find(PlannerPresetNames()), std::string::npos);
}

}  // namespace
}  // namespace trajlib::maze
