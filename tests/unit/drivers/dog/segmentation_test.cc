// Tests of drivers/dog/segmentation.h: cutting synthetic recordings into steps.
#include "drivers/dog/segmentation.h"

#include <gtest/gtest.h>

#include <vector>

#include "drivers/dog/kinematics.h"
#include "tests/support/dog_recordings.h"

namespace trajlib::dog {
namespace {

using testing::Append;
using testing::kAllDown;
using testing::Lifted;
using testing::StandingRecording;
using Contacts = std::vector<std::array<bool, kNumLegs>>;

// A crawl FL, HR, FR, HL: 30 rows standing, then per leg 40 rows in the air and 50 down (the
// last stance 20 rows). Touchdowns at rows 70, 160, 250, 340; 360 rows.
Contacts Crawl() {
  Contacts c;
  Append(&c, 30, kAllDown);
  for (Leg leg : kCrawlOrder) {
    Append(&c, 40, Lifted(leg));
    Append(&c, leg == kHL ? 20 : 50, kAllDown);
  }
  return c;
}

struct Expected {
  std::size_t first, end;
  Leg leg;
};
const std::vector<Expected> kCrawlSteps = {
    {0, 71, kFL}, {70, 161, kHR}, {160, 251, kFR}, {250, 341, kHL}};

void ExpectCrawlSteps(const Segmentation& s, const Recording& r) {
  ASSERT_EQ(s.steps.size(), kCrawlSteps.size());
  EXPECT_EQ(s.touchdowns, 4);
  EXPECT_EQ(s.lead_in_rows, 0u);
  EXPECT_EQ(s.tail_rows, 19u);  // rows 341..359
  for (std::size_t k = 0; k < kCrawlSteps.size(); ++k) {
    const BehaviourStep& step = s.steps[k];
    const Expected& e = kCrawlSteps[k];
    EXPECT_EQ(step.first_row, e.first) << "step " << k;
    EXPECT_EQ(step.end_row, e.end) << "step " << k;
    ASSERT_EQ(step.rows.size(), e.end - e.first);
    // To the control period: the step begins at its touchdown's row and ends at the next one's.
    EXPECT_EQ(step.rows.front().t, r.rows[e.first].t);
    EXPECT_EQ(step.rows.back().t, r.rows[e.end - 1].t);
    EXPECT_EQ(step.rows.back().t, static_cast<double>(e.end - 1) * kRecordingPeriod);
    EXPECT_EQ(step.stance, kAllDown) << "step " << k;
    std::array<bool, kNumLegs> moving{};
    moving[e.leg] = true;
    EXPECT_EQ(step.moving, moving) << "step " << k;
    EXPECT_EQ(step.recording, "crawl.csv");
    EXPECT_EQ(step.terrain, "flat");
  }
}

TEST(SegmentationTest, ACleanCrawlIsCutAtEachTouchdown) {
  const Recording r = StandingRecording(Crawl());
  auto s = Segment(r, "crawl.csv");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ExpectCrawlSteps(*s, r);
  // Consecutive steps share the touchdown row.
  for (std::size_t k = 1; k < s->steps.size(); ++k) {
    EXPECT_EQ(s->steps[k].first_row + 1, s->steps[k - 1].end_row);
    EXPECT_EQ(s->steps[k].start, s->steps[k - 1].end);
  }
}

TEST(SegmentationTest, StartAndEndFeetAreForwardKinematicsOfTheRecordedPoseAndAngles) {
  Recording r = StandingRecording(Crawl());
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    r.rows[i].trunk_orientation = Eigen::Quaterniond(
        Eigen::AngleAxisd(0.001 * static_cast<double>(i), Eigen::Vector3d::UnitZ()));
    r.rows[i].q[JointIndex(kHR, kHipPitch)] += 0.001 * static_cast<double>(i % 50);
  }
  auto s = Segment(r, "crawl.csv");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  for (const BehaviourStep& step : s->steps) {
    for (const auto& [stance, row] : {std::pair{step.start, r.rows[step.first_row]},
                                      std::pair{step.end, r.rows[step.end_row - 1]}}) {
      Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
      trunk.translate(row.trunk_position);
      trunk.rotate(row.trunk_orientation);
      for (Leg leg : kAllLegs) {
        const Eigen::Vector3d want =
            FootPosition(trunk, leg, row.q.segment<3>(JointIndex(leg, kHipRoll)));
        EXPECT_LT((stance.foot(leg) - want).norm(), 1e-12) << LegName(leg);
      }
    }
    // The start stance differs from step to step (the trunk turns).
    EXPECT_NE(step.start, step.end);
  }
  // On flat ground at z = 0 in the home pose, every foot centre is one radius up.
  EXPECT_NEAR(s->steps[0].start.foot(kFL).z(), kFootRadius, 1e-12);
}

TEST(SegmentationTest, ContactChatterIsDebounced) {
  Contacts c = Crawl();
  const auto set = [&](std::size_t row, Leg leg, bool v) { c[row][leg] = v; };
  // FL lands lightly at 70: single contacts between gaps for 12 rows.
  for (std::size_t i : {71, 72, 73, 75, 77, 78, 80}) set(i, kFL, false);
  // HR bounces after its touchdown at 160.
  for (std::size_t i : {161, 163, 164, 167}) set(i, kHR, false);
  // A stance foot unloaded for 19 rows while HR is in the air (shorter than the lift-off hold).
  for (std::size_t i = 125; i < 144; ++i) set(i, kFL, false);
  // FR touches the ground for 3 rows 15 rows into its flight (210..249): the flight counts from
  // after the touch, and still ends at 250.
  for (std::size_t i : {225, 226, 227}) set(i, kFR, true);
  // A one-row gap of FR while it stands.
  set(300, kFR, false);
  const Recording r = StandingRecording(c);
  auto s = Segment(r, "crawl.csv");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ExpectCrawlSteps(*s, r);
  // The raw flags stay in the rows.
  EXPECT_FALSE(s->steps[0].rows[71].contact[kFL]);
  // Without debouncing the same recording falls apart into more steps than it has.
  SegmentOptions raw;
  raw.touchdown_hold = 1;
  raw.lift_off_hold = 1;
  auto undebounced = Segment(r, "crawl.csv", raw);
  ASSERT_TRUE(undebounced.ok());
  EXPECT_GT(undebounced->touchdowns, 4);
}

TEST(SegmentationTest, ABrushInMidFlightIsNoTouchdown) {
  // FL in the air 30..99 (0.7 s), brushing the ground at 55..57 with 42 rows of flight after.
  Contacts c;
  Append(&c, 30, kAllDown);
  Append(&c, 70, Lifted(kFL));
  Append(&c, 30, kAllDown);
  for (std::size_t i : {55, 56, 57}) c[i][kFL] = true;
  const Recording r = StandingRecording(c);
  auto s = Segment(r, "d");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->steps.size(), 1u);
  EXPECT_EQ(s->steps[0].end_row, 101u);
  // A touchdown that need not hold would count the brush.
  SegmentOptions no_hold;
  no_hold.touchdown_hold = 1;
  auto loose = Segment(r, "d", no_hold);
  ASSERT_TRUE(loose.ok());
  EXPECT_EQ(loose->touchdowns, 2);
  EXPECT_EQ(loose->steps[0].end_row, 56u);
}

TEST(SegmentationTest, DebouncedContactsFollowTheHolds) {
  Contacts c;
  Append(&c, 5, kAllDown);
  Append(&c, 20, Lifted(kFL));  // rows 5..24: a lift-off at 5
  Append(&c, 1, kAllDown);      // 25: contact, then 26..35 in the air: only 10 rows
  Append(&c, 10, Lifted(kFL));
  Append(&c, 20, kAllDown);  // 36..55
  const auto d =
      DebouncedContacts(StandingRecording(c).rows, kTouchdownHoldPeriods, kLiftOffHoldPeriods);
  ASSERT_EQ(d.size(), c.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    EXPECT_EQ(d[i][kFL], i < 5 || i >= 25) << "row " << i;
    EXPECT_TRUE(d[i][kHR]);
  }
  // With a lift-off hold of 10 the gap at 26 is a lift-off too, so 25 is no touchdown (it does
  // not hold 10 periods) and the foot lands at 36.
  const auto strict = DebouncedContacts(StandingRecording(c).rows, 10, 10);
  for (std::size_t i = 0; i < strict.size(); ++i) {
    EXPECT_EQ(strict[i][kFL], i < 5 || i >= 36) << "row " << i;
  }
}

TEST(SegmentationTest, ALeadInWithAFootInTheAirIsDropped) {
  Contacts c;
  Append(&c, 25, Lifted(kFL));  // the recording starts with FL in the air for 0.25 s
  Append(&c, 50, kAllDown);     // lands at 25
  Append(&c, 40, Lifted(kHR));
  Append(&c, 25, kAllDown);  // touchdown at 115
  auto s = Segment(StandingRecording(c), "d");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->lead_in_rows, 25u);
  EXPECT_EQ(s->touchdowns, 1);  // the landing at 25 ends the lead-in, not a step
  ASSERT_EQ(s->steps.size(), 1u);
  EXPECT_EQ(s->steps[0].first_row, 25u);
  EXPECT_EQ(s->steps[0].end_row, 116u);
  EXPECT_EQ(s->steps[0].stance, kAllDown);

  // A foot in the air for less than the lift-off hold at the start counts as down.
  Contacts brief;
  Append(&brief, 10, Lifted(kFL));
  Append(&brief, 40, kAllDown);
  Append(&brief, 40, Lifted(kHR));
  Append(&brief, 10, kAllDown);
  auto b = Segment(StandingRecording(brief), "d");
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(b->lead_in_rows, 0u);
  ASSERT_EQ(b->steps.size(), 1u);
  EXPECT_EQ(b->steps[0].first_row, 0u);
  EXPECT_EQ(b->steps[0].end_row, 91u);
}

TEST(SegmentationTest, OverlappingOrSimultaneousLandingsAreOneTouchdown) {
  // FL in the air 30..69, HR 60..99: FL lands while HR is up; the dog is on four feet at 100.
  Contacts c;
  Append(&c, 30, kAllDown);
  Append(&c, 30, Lifted(kFL));
  Append(&c, 10, {false, true, true, false});
  Append(&c, 30, Lifted(kHR));
  Append(&c, 30, kAllDown);
  auto s = Segment(StandingRecording(c), "d");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->steps.size(), 1u);
  EXPECT_EQ(s->touchdowns, 1);
  EXPECT_EQ(s->steps[0].end_row, 101u);
  EXPECT_EQ(s->steps[0].moving, (std::array<bool, kNumLegs>{true, false, false, true}));

  Contacts both;
  Append(&both, 30, kAllDown);
  Append(&both, 40, {false, true, true, false});
  Append(&both, 30, kAllDown);
  auto t = Segment(StandingRecording(both), "d");
  ASSERT_TRUE(t.ok());
  ASSERT_EQ(t->steps.size(), 1u);
  EXPECT_EQ(t->steps[0].end_row, 71u);
}

TEST(SegmentationTest, ATouchdownInTheLastRowsCountsAndTheTailIsDropped) {
  Contacts c;
  Append(&c, 30, kAllDown);
  Append(&c, 40, Lifted(kFL));
  Append(&c, 3, kAllDown);  // touchdown at 70, three rows before the end
  auto s = Segment(StandingRecording(c), "d");
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->steps.size(), 1u);
  EXPECT_EQ(s->steps[0].end_row, 71u);
  EXPECT_EQ(s->tail_rows, 2u);
  // A step the recording cuts off in the air is part of the dropped tail.
  Append(&c, 40, Lifted(kHR));
  s = Segment(StandingRecording(c), "d");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->steps.size(), 1u);
  EXPECT_EQ(s->tail_rows, 42u);
}

TEST(SegmentationTest, WholeKeepsOneBehaviour) {
  const Recording r = StandingRecording(Crawl());
  SegmentOptions whole;
  whole.whole = true;
  auto s = Segment(r, "crawl.csv", whole);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  ASSERT_EQ(s->steps.size(), 1u);
  EXPECT_EQ(s->touchdowns, 4);
  EXPECT_EQ(s->lead_in_rows, 0u);
  EXPECT_EQ(s->tail_rows, 0u);
  const BehaviourStep& b = s->steps[0];
  EXPECT_EQ(b.first_row, 0u);
  EXPECT_EQ(b.end_row, r.rows.size());
  EXPECT_EQ(b.rows.size(), r.rows.size());
  EXPECT_EQ(b.moving, kAllDown);  // every leg moved
  EXPECT_EQ(b.start, Stance(FootCentres(r.rows.front())));
  EXPECT_EQ(b.end, Stance(FootCentres(r.rows.back())));
}

TEST(SegmentationTest, NoTouchdownIsRefused) {
  Contacts standing(200, kAllDown);
  Contacts lifted;
  Append(&lifted, 50, kAllDown);
  Append(&lifted, 100, Lifted(kFL));  // lifts and never lands
  Contacts chatter(200, kAllDown);    // flags that flicker but never make a flight
  for (std::size_t i = 10; i < 200; i += 7) chatter[i][kHL] = false;
  for (const Contacts& c : {standing, lifted, chatter}) {
    for (bool whole : {false, true}) {
      SegmentOptions o;
      o.whole = whole;
      auto s = Segment(StandingRecording(c), "d", o);
      ASSERT_FALSE(s.ok());
      EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
      EXPECT_EQ(s.status().message().rfind("no touchdown", 0), 0u) << s.status().message();
    }
  }
  EXPECT_EQ(Segment(Recording{}, "d").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace trajlib::dog
