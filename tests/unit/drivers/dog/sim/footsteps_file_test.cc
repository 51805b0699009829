// Tests of footsteps files: both JSON forms, the optional height, each refusal naming the step
// and the field, and the reach check from the stance the earlier steps leave.
#include "drivers/dog/sim/footsteps_file.h"

#include <gtest/gtest.h>

#include <string>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog::sim {
namespace {

// 1 m x 0.6 m of flat ground at 2 cm, around the origin.
Heightmap Flat() { return Heightmap(-0.5, -0.3, 0.02, 51, 31, 0.01); }

Vector12d HomeFeet() {
  Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
  trunk.translation() = Eigen::Vector3d(0, 0, kHomeTrunkHeight + 0.01);
  return FootPositions(trunk, HomeJointAngles());
}

TEST(FootstepsFileTest, ReadsAnArrayOrAnObjectHoldingIt) {
  const Heightmap flat = Flat();
  for (const char* text : {R"([{"leg": "FL", "x": 0.12, "y": 0.07}, {"leg": "HR", "x": -0.1,
                              "y": -0.07, "z": 0.05}])",
                           R"({"name": "two", "steps": [{"leg": "FL", "x": 0.12, "y": 0.07},
                              {"leg": "HR", "x": -0.1, "y": -0.07, "z": 0.05}]})"}) {
    const StatusOr<std::vector<Footstep>> steps = ParseFootsteps(text, "s.json", flat);
    ASSERT_TRUE(steps.ok()) << steps.status().ToString();
    ASSERT_EQ(steps->size(), 2u);
    EXPECT_EQ((*steps)[0].leg, kFL);
    EXPECT_DOUBLE_EQ((*steps)[0].target.x(), 0.12);
    EXPECT_DOUBLE_EQ((*steps)[0].target.y(), 0.07);
    // No z: the foot centre on the ground, a foot radius above it.
    EXPECT_NEAR((*steps)[0].target.z(), 0.01 + kFootRadius, 1e-12);
    EXPECT_EQ((*steps)[1].leg, kHR);
    EXPECT_DOUBLE_EQ((*steps)[1].target.z(), 0.05);
  }
  const StatusOr<std::vector<Footstep>> none = ParseFootsteps("[]", "s.json", flat);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
}

TEST(FootstepsFileTest, RefusesEachMalformedStepNamingItAndTheField) {
  const Heightmap flat = Flat();
  const struct {
    const char* text;
    const char* message;
  } cases[] = {
      {"{", "s.json: not valid JSON"},
      {R"({"step": []})", "s.json: expected an array of steps"},
      {R"("steps")", "s.json: expected an array of steps"},
      {R"([{"leg": "FL", "x": 0.1, "y": 0}, 5])", "s.json: steps[1] must be an object"},
      {R"([{"leg": 3, "x": 0.1, "y": 0}])", "s.json: steps[0].leg must be a leg name"},
      {R"([{"leg": "XX", "x": 0.1, "y": 0}])", "unknown leg 'XX' (FL, FR, HL, HR)"},
      {R"([{"leg": "FL", "x": 0.1}])", "s.json: steps[0].y is missing"},
      {R"([{"leg": "FL", "x": "0.1", "y": 0}])", "s.json: steps[0].x must be a finite number"},
      {R"([{"leg": "FL", "x": 0.1, "y": 0, "z": null}])",
       "s.json: steps[0].z must be a finite number"},
      // nlohmann's parser refuses a number beyond a double's range.
      {R"([{"leg": "FL", "x": 1e400, "y": 0}])", "s.json: not valid JSON"},
      {R"([{"leg": "FL", "x": 50, "y": 0.07}])", "s.json: steps[0]: (50, 0.07) is off the terrain"},
  };
  for (const auto& c : cases) {
    const StatusOr<std::vector<Footstep>> steps = ParseFootsteps(c.text, "s.json", flat);
    ASSERT_FALSE(steps.ok()) << c.text;
    EXPECT_EQ(steps.status().code(), StatusCode::kInvalidArgument) << c.text;
    EXPECT_NE(steps.status().message().find(c.message), std::string::npos)
        << c.text << " -> " << steps.status().ToString();
  }
}

TEST(FootstepsFileTest, ChecksEachStepsReachFromTheStanceBeforeIt) {
  const Heightmap flat = Flat();
  const Vector12d feet = HomeFeet();
  // A short step of each front leg is within reach.
  std::vector<Footstep> steps = {{kFL, FootholdOn(flat, feet[3 * kFL] + 0.03, feet[3 * kFL + 1])},
                                 {kFR, FootholdOn(flat, feet[3 * kFR] + 0.03, feet[3 * kFR + 1])}};
  EXPECT_TRUE(CheckFootstepsReachable("s.json", flat, feet, steps).ok());
  // Then HR half a metre up: the second step's stance cannot be stood in.
  steps.insert(steps.begin() + 1,
               Footstep{kHR, Eigen::Vector3d(feet[3 * kHR], feet[3 * kHR + 1], 0.5)});
  const Status st = CheckFootstepsReachable("s.json", flat, feet, steps);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("s.json: steps[1] (HR to "), std::string::npos) << st.ToString();
  EXPECT_NE(st.message().find("out of reach from the body pose after it"), std::string::npos);
}

}  // namespace
}  // namespace trajlib::dog::sim
