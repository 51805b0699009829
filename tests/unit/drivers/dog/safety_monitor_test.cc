// Tests of drivers/dog/safety_monitor.h on hand-made stances.
#include "drivers/dog/safety_monitor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/dog_stances.h"

namespace trajlib::dog {
namespace {

// Feet on the corners of a 0.2 m × 0.15 m rectangle: every support triangle is a right
// triangle with legs 0.2 and 0.15 (hypotenuse 0.25), in-radius (0.2 + 0.15 − 0.25) / 2 = 0.05.
Stance Rectangle() { return testing::RectangleStance(0.1, 0.075, 0.01); }

Step StepTo(const Stance& s, Leg leg, double x, double y, double z = 0.01) {
  return {leg, s.foot(leg), {x, y, z}};
}

TEST(SafetyMonitorTest, ForwardStepFromRectangleIsSafe) {
  const Stance s = Rectangle();
  const SafetyVerdict v = CheckStep(s, StepTo(s, kFL, 0.15, 0.075));
  EXPECT_TRUE(v.safe()) << v.ToString();
  EXPECT_EQ(v.flight, kFL);
  EXPECT_EQ(v.next_flight, kHR);
  EXPECT_NEAR(v.inradius, 0.05, 1e-12);
  // Next support FL' (0.15, 0.075), FR, HL: base 0.25, height 0.15, sides 0.25, √(0.05² + 0.15²).
  EXPECT_NEAR(v.next_inradius, 2 * 0.5 * 0.25 * 0.15 / (0.5 + std::hypot(0.05, 0.15)), 1e-12);
  EXPECT_NEAR(v.diagonal, std::hypot(0.25, 0.15), 1e-12);
}

TEST(SafetyMonitorTest, EquilateralSupportHasItsKnownInRadius) {
  // FR, HL, HR on an equilateral triangle of side a: in-radius a / (2 √3).
  for (double a : {0.16, 0.12}) {
    Stance s;
    s.set_foot(kHL, {0.0, a / 2, 0.0});
    s.set_foot(kHR, {0.0, -a / 2, 0.0});
    s.set_foot(kFR, {a * std::sqrt(3.0) / 2, 0.0, 0.0});
    s.set_foot(kFL, {0.1, 0.1, 0.0});
    const SafetyVerdict v = CheckStep(s, StepTo(s, kFL, 0.12, 0.12, 0.0));
    EXPECT_NEAR(v.inradius, a / (2 * std::sqrt(3.0)), 1e-12);
    if (a / (2 * std::sqrt(3.0)) < 0.04) {
      EXPECT_EQ(v.reason, SafetyReason::kSmallSupport) << v.ToString();
    } else {
      EXPECT_NE(v.reason, SafetyReason::kSmallSupport) << v.ToString();
    }
  }
}

TEST(SafetyMonitorTest, InRadiusLimitIsInclusive) {
  const Stance s = Rectangle();
  const Step step = StepTo(s, kFL, 0.15, 0.075);
  SafetyLimits limits;
  limits.min_inradius = 0.05 - 1e-9;
  EXPECT_TRUE(CheckStep(s, step, limits).safe());
  limits.min_inradius = 0.05 + 1e-9;
  EXPECT_EQ(CheckStep(s, step, limits).reason, SafetyReason::kSmallSupport);
}

TEST(SafetyMonitorTest, SmallSupportOfTheProbableNextStepIsUnsafe) {
  // FL onto (0.1, 0): the next support (FL', FR, HL) has area2 0.015 and perimeter
  // 0.075 + 0.25 + √(0.2² + 0.075²), in-radius ≈ 0.0279 m.
  const Stance s = Rectangle();
  const SafetyVerdict v = CheckStep(s, StepTo(s, kFL, 0.1, 0.0));
  EXPECT_EQ(v.reason, SafetyReason::kSmallNextSupport) << v.ToString();
  EXPECT_NEAR(v.next_inradius, 0.015 / (0.325 + std::hypot(0.2, 0.075)), 1e-12);
  EXPECT_NEAR(v.inradius, 0.05, 1e-12);
}

TEST(SafetyMonitorTest, TooWideDiagonalIsUnsafe) {
  const Stance s = Rectangle();
  // FL to x = 0.22: diagonal to HR √(0.32² + 0.15²) ≈ 0.353 m, safe.
  EXPECT_TRUE(CheckStep(s, StepTo(s, kFL, 0.22, 0.075)).safe());
  // FL to x = 0.25: √(0.35² + 0.15²) ≈ 0.381 m > 0.36 m.
  const SafetyVerdict v = CheckStep(s, StepTo(s, kFL, 0.25, 0.075));
  EXPECT_EQ(v.reason, SafetyReason::kWideDiagonal) << v.ToString();
  EXPECT_NEAR(v.diagonal, std::hypot(0.35, 0.15), 1e-12);
  // A hind foot checks its own diagonal (HR ↔ FL) after the step.
  const SafetyVerdict h = CheckStep(s, StepTo(s, kHR, -0.25, -0.2));
  EXPECT_EQ(h.reason, SafetyReason::kWideDiagonal) << h.ToString();
  EXPECT_EQ(h.next_flight, kFR);
}

TEST(SafetyMonitorTest, DiagonalIsMeasuredInThreeDimensions) {
  // In the plane 0.353 m (safe above); 0.12 m higher makes it √(0.353² + 0.12²) ≈ 0.373 m.
  const Stance s = Rectangle();
  const SafetyVerdict v = CheckStep(s, StepTo(s, kFL, 0.22, 0.075, 0.13));
  EXPECT_EQ(v.reason, SafetyReason::kWideDiagonal) << v.ToString();
}

TEST(SafetyMonitorTest, NonFiniteInputIsInvalid) {
  Stance s = Rectangle();
  EXPECT_EQ(CheckStep(s, StepTo(s, kFL, std::nan(""), 0.0)).reason, SafetyReason::kInvalid);
  s.feet[5] = std::numeric_limits<double>::infinity();
  const SafetyVerdict v = CheckStep(s, StepTo(s, kFL, 0.15, 0.075));
  EXPECT_EQ(v.reason, SafetyReason::kInvalid);
  EXPECT_FALSE(v.safe());
  EXPECT_TRUE(std::isnan(v.inradius));
}

TEST(SafetyMonitorTest, ToStringCarriesReasonAndNumbers) {
  const Stance s = Rectangle();
  const std::string safe = CheckStep(s, StepTo(s, kFL, 0.15, 0.075)).ToString();
  EXPECT_EQ(safe.rfind("safe: FL inradius 0.0500 m, next (HR)", 0), 0u) << safe;
  const std::string wide = CheckStep(s, StepTo(s, kFL, 0.25, 0.075)).ToString();
  EXPECT_EQ(wide.rfind("unsafe (wide-diagonal): FL", 0), 0u) << wide;
  EXPECT_NE(wide.find("diagonal 0.3808 m"), std::string::npos) << wide;
  EXPECT_EQ(SafetyReasonName(SafetyReason::kSmallNextSupport), "small-next-support");
}

}  // namespace
}  // namespace trajlib::dog
