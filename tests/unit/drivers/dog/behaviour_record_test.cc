// Tests of drivers/dog/behaviour_record.h: recordings and demonstrated steps as records.
#include "drivers/dog/behaviour_record.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tests/support/dog_recordings.h"

namespace trajlib::dog {
namespace {

using testing::Append;
using testing::kAllDown;
using testing::Lifted;
using testing::StandingRecording;

Recording Demo() {
  std::vector<std::array<bool, kNumLegs>> c;
  Append(&c, 30, kAllDown);
  Append(&c, 40, Lifted(kFL));
  Append(&c, 50, kAllDown);
  Append(&c, 40, Lifted(kHR));
  Append(&c, 20, kAllDown);
  Recording r = StandingRecording(c);
  r.terrain = "rocks1";
  r.note = "alice";
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    r.rows[i].t = 0.3 + static_cast<double>(i) * kRecordingPeriod;
    r.rows[i].trunk_orientation = Eigen::Quaterniond(
        Eigen::AngleAxisd(1e-3 * static_cast<double>(i) + 1.0 / 3.0, Eigen::Vector3d::UnitZ()));
    r.rows[i].q[JointIndex(kHL, kKnee)] += 1.0 / 7.0 * 1e-3 * static_cast<double>(i);
  }
  return r;
}

void ExpectSameRows(const std::vector<RecordingRow>& a, const std::vector<RecordingRow>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].t, b[i].t);
    EXPECT_EQ(a[i].trunk_position, b[i].trunk_position);
    EXPECT_EQ(a[i].trunk_orientation.coeffs(), b[i].trunk_orientation.coeffs());
    EXPECT_EQ(a[i].q, b[i].q);
    EXPECT_EQ(a[i].contact, b[i].contact);
  }
}

TEST(BehaviourRecordTest, ARecordingRoundTripsThroughItsRecordAndBytes) {
  const Recording r = Demo();
  const records::Recording record = RecordingToRecord(r, "demo.csv");
  EXPECT_EQ(record.name(), "demo.csv");
  EXPECT_EQ(record.rows().t_size(), static_cast<int>(r.rows.size()));
  EXPECT_EQ(record.rows().trunk_poses_size(), 7 * static_cast<int>(r.rows.size()));
  EXPECT_EQ(record.rows().trunk_poses(3), r.rows[0].trunk_orientation.w());  // x y z, then w
  records::Recording parsed;
  ASSERT_TRUE(parsed.ParseFromString(record.SerializeAsString()));
  auto back = RecordingFromRecord(parsed);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->terrain, "rocks1");
  EXPECT_EQ(back->note, "alice");
  ExpectSameRows(back->rows, r.rows);
}

TEST(BehaviourRecordTest, ABadRecordingRecordIsRefused) {
  records::Recording record = RecordingToRecord(Demo(), "demo.csv");
  records::Recording short_poses = record;
  short_poses.mutable_rows()->mutable_trunk_poses()->RemoveLast();
  auto s = RecordingFromRecord(short_poses);
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.status().message().rfind("recording 'demo.csv': the row columns disagree", 0), 0u)
      << s.status().message();
  records::Recording nan = record;
  nan.mutable_rows()->set_joint_angles(12 * 5 + 2, std::nan(""));
  s = RecordingFromRecord(nan);
  EXPECT_EQ(s.status().message().rfind("recording 'demo.csv': row 5 (t 0.35 s): FL_knee: nan", 0),
            0u)
      << s.status().message();
  records::Recording back_in_time = record;
  back_in_time.mutable_rows()->set_t(9, 0.0);
  EXPECT_NE(RecordingFromRecord(back_in_time).status().message().find("row 9"), std::string::npos);
  EXPECT_FALSE(RecordingFromRecord(records::Recording{}).ok());  // no rows
}

TEST(BehaviourRecordTest, AStepRoundTripsThroughItsRecordAndBytes) {
  auto seg = Segment(Demo(), "demo.csv");
  ASSERT_TRUE(seg.ok()) << seg.status().ToString();
  ASSERT_EQ(seg->steps.size(), 2u);
  for (const BehaviourStep& step : seg->steps) {
    const records::BehaviourStep record = BehaviourStepToRecord(step);
    EXPECT_EQ(record.stance_size(), 4);
    EXPECT_EQ(record.start_feet_size(), 12);
    records::BehaviourStep parsed;
    ASSERT_TRUE(parsed.ParseFromString(record.SerializeAsString()));
    auto back = BehaviourStepFromRecord(parsed);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->recording, "demo.csv");
    EXPECT_EQ(back->terrain, "rocks1");
    EXPECT_EQ(back->first_row, step.first_row);
    EXPECT_EQ(back->end_row, step.end_row);
    EXPECT_EQ(back->stance, step.stance);
    EXPECT_EQ(back->moving, step.moving);
    EXPECT_EQ(back->start, step.start);
    EXPECT_EQ(back->end, step.end);
    ExpectSameRows(back->rows, step.rows);
  }
  EXPECT_EQ(BehaviourStepToRecord(seg->steps[1]).moving(kHR), true);
  EXPECT_EQ(BehaviourStepToRecord(seg->steps[1]).moving(kFL), false);
}

TEST(BehaviourRecordTest, ABadStepRecordIsRefusedNamingTheStep) {
  auto seg = Segment(Demo(), "demo.csv");
  ASSERT_TRUE(seg.ok());
  const records::BehaviourStep good = BehaviourStepToRecord(seg->steps[1]);  // rows 70..161
  ASSERT_TRUE(BehaviourStepFromRecord(good).ok());
  const auto expect_refused = [](const records::BehaviourStep& r, const std::string& what,
                                 const std::string& rows = "70..161") {
    auto s = BehaviourStepFromRecord(r);
    ASSERT_FALSE(s.ok()) << what;
    EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(
        s.status().message().rfind("step of recording 'demo.csv' rows " + rows + ": " + what, 0),
        0u)
        << s.status().message();
  };
  records::BehaviourStep r = good;
  r.mutable_rows()->mutable_contacts()->RemoveLast();
  expect_refused(r, "the row columns disagree");
  r = good;
  r.set_end_row(160);
  expect_refused(r, "holds 91 rows, not end_row - first_row", "70..160");
  r = good;
  r.mutable_stance()->RemoveLast();
  expect_refused(r, "stance holds 3 flags, want 4");
  r = good;
  r.add_moving(true);
  expect_refused(r, "moving holds 5 flags, want 4");
  r = good;
  r.mutable_start_feet()->RemoveLast();
  expect_refused(r, "start_feet holds 11 numbers, want 12");
  r = good;
  r.set_end_feet(4, INFINITY);
  expect_refused(r, "end_feet is not finite");
  r = good;
  r.mutable_rows()->set_trunk_poses(7 * 3 + 3, 0.5);  // qw of the step's fourth row
  expect_refused(r, "row 73: qw..qz: the trunk quaternion has norm");
  r = good;
  r.clear_rows();
  r.set_end_row(70);
  expect_refused(r, "no rows", "70..70");
}

}  // namespace
}  // namespace trajlib::dog
