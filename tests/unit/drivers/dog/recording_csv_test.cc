// Tests of drivers/dog/recording_csv.h and recording_check.h: the demonstration CSV format, its
// refusals, and the checks of a recording against its terrain.
#include "drivers/dog/recording_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/recording_check.h"
#include "tests/support/dog_recordings.h"

namespace trajlib::dog {
namespace {

using testing::kAllDown;
using testing::Lifted;
using testing::StandingRecording;

std::string Csv(const Recording& r) {
  std::ostringstream out;
  EXPECT_TRUE(WriteRecordingCsv(r, out).ok());
  return out.str();
}

StatusOr<Recording> Read(const std::string& text) {
  std::istringstream in(text);
  return ReadRecordingCsv(in, "demo.csv");
}

// The text with line `line` (from 1) replaced by what `edit` makes of it.
template <typename Edit>
std::string EditLine(const std::string& text, int line, Edit edit) {
  std::istringstream in(text);
  std::string out, l;
  for (int n = 1; std::getline(in, l); ++n) out += (n == line ? edit(l) : l) + "\n";
  return out;
}

// Line `line` with field `field` (from 0) set to `value`.
std::string SetField(const std::string& text, int line, int field, const std::string& value) {
  return EditLine(text, line, [&](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string s; std::getline(ss, s, ',');) f.push_back(s);
    f.at(static_cast<std::size_t>(field)) = value;
    std::string joined;
    for (std::size_t i = 0; i < f.size(); ++i) joined += (i ? "," : "") + f[i];
    return joined;
  });
}

Recording FiveRows() {
  std::vector<std::array<bool, kNumLegs>> c(5, kAllDown);
  c[2] = Lifted(kHR);
  return StandingRecording(c);
}

TEST(RecordingCsvTest, TheHeaderNamesTheColumns) {
  const std::string text = Csv(FiveRows());
  EXPECT_NE(text.find("# terrain: flat\n"
                      "t,x,y,z,qw,qx,qy,qz,FL_roll,FL_pitch,FL_knee,FR_roll,FR_pitch,FR_knee,"
                      "HL_roll,HL_pitch,HL_knee,HR_roll,HR_pitch,HR_knee,FL_contact,FR_contact,"
                      "HL_contact,HR_contact\n0,0,0,"),
            std::string::npos)
      << text;
  EXPECT_EQ(RecordingColumnName(0), "t");
  EXPECT_EQ(RecordingColumnName(7), "qz");
  EXPECT_EQ(RecordingColumnName(10), "FL_knee");
  EXPECT_EQ(RecordingColumnName(19), "HR_knee");
  EXPECT_EQ(RecordingColumnName(23), "HR_contact");
}

TEST(RecordingCsvTest, WriterAndReaderRoundTripToTheBit) {
  Recording r = FiveRows();
  r.note = "alice, run 3: über rocks";
  // Numbers that need all 17 digits, and a quaternion that is unit only to rounding.
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    RecordingRow& row = r.rows[i];
    row.t = 0.1 + static_cast<double>(i) * kRecordingPeriod;
    row.trunk_position = {1.0 / 3.0 + 1e-9 * static_cast<double>(i), -2.0 / 7.0, 0.1456789012345};
    row.trunk_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(
        0.1 * static_cast<double>(i) + 1e-3, Eigen::Vector3d(1, 2, 3).normalized()));
    row.q[4] = 0.987654321012345678 - 1e-12 * static_cast<double>(i);
  }
  auto back = Read(Csv(r));
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->terrain, "flat");
  EXPECT_EQ(back->note, r.note);
  ASSERT_EQ(back->rows.size(), r.rows.size());
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const RecordingRow& a = r.rows[i];
    const RecordingRow& b = back->rows[i];
    EXPECT_EQ(a.t, b.t);
    EXPECT_EQ(a.trunk_position, b.trunk_position);
    EXPECT_EQ(a.trunk_orientation.coeffs(), b.trunk_orientation.coeffs());
    EXPECT_EQ(a.q, b.q);
    EXPECT_EQ(a.contact, b.contact);
  }
  EXPECT_FALSE(back->rows[2].contact[kHR]);
}

TEST(RecordingCsvTest, TheReadmeExampleReads) {
  std::ifstream readme(std::string(TRAJLIB_SOURCE_DIR) + "/drivers/dog/README.md");
  ASSERT_TRUE(readme);
  std::stringstream all;
  all << readme.rdbuf();
  const std::string text = all.str();
  const std::size_t format = text.find("**The CSV format**");
  ASSERT_NE(format, std::string::npos);
  const std::size_t begin = text.find("```\n", format) + 4;
  const std::size_t end = text.find("```", begin);
  auto r = Read(text.substr(begin, end - begin));
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(r->terrain, "rocks1");
  EXPECT_EQ(r->note, "alice, gap crossing 2");
  ASSERT_EQ(r->rows.size(), 1u);
  EXPECT_EQ(r->rows[0].q, HomeJointAngles());
}

TEST(RecordingCsvTest, CommentsBlankLinesSpacesAndCrlfAreAccepted) {
  std::string text = "# made by: trajlib-dog demo\n#plain comment\n# terrain:  rocks1 \n\n" +
                     Csv(StandingRecording({kAllDown, kAllDown})).substr(16) + "\n\n";
  text = SetField(text, 6, 1, " 0.0001 ");
  std::string crlf;
  for (char ch : text) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  for (const std::string& t : {text, crlf}) {
    auto r = Read(t);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    EXPECT_EQ(r->terrain, "rocks1");
    EXPECT_EQ(r->note, "");
    ASSERT_EQ(r->rows.size(), 2u);
    EXPECT_EQ(r->rows[0].trunk_position.x(), 0.0001);
  }
}

TEST(RecordingCsvTest, TheWriterRefusesALineBreakInTheNote) {
  Recording r = FiveRows();
  r.note = "two\nlines";
  std::ostringstream out;
  EXPECT_EQ(WriteRecordingCsv(r, out).code(), StatusCode::kInvalidArgument);
  r.note.clear();
  r.terrain = "a\rb";
  EXPECT_EQ(WriteRecordingCsv(r, out).code(), StatusCode::kInvalidArgument);
}

// Each refusal names the line and the field. Line 1 is "# terrain: flat", line 2 the header,
// line 3 the first row (t 0), line 4 the second (t 0.01), and so on.
TEST(RecordingCsvTest, EveryRefusalNamesTheLineAndTheField) {
  const std::string good = Csv(FiveRows());
  ASSERT_TRUE(Read(good).ok());
  const double knee_limit = Limit(kFL, kKnee).upper;  // 1.0
  struct Case {
    std::string text;
    std::string message;
  };
  const std::vector<Case> cases = {
      {EditLine(good, 2, [](const std::string& l) { return l.substr(0, l.rfind(',')); }),
       "demo.csv: line 2: the header has 23 columns, want 24"},
      {EditLine(good, 2,
                [](const std::string& l) {
                  return l.substr(0, l.find("FL_roll")) + "FL_hip_roll" +
                         l.substr(l.find("FL_roll") + 7);
                }),
       "demo.csv: line 2: header column 9 is 'FL_hip_roll', want 'FL_roll'"},
      {EditLine(good, 5, [](const std::string& l) { return l.substr(0, l.rfind(',')); }),
       "demo.csv: line 5: 23 fields, want 24"},
      {EditLine(good, 5, [](const std::string& l) { return l + ",1"; }),
       "demo.csv: line 5: 25 fields, want 24"},
      {SetField(good, 4, 10, "abc"), "demo.csv: line 4: FL_knee 'abc' is not a number"},
      {SetField(good, 4, 2, ""), "demo.csv: line 4: y '' is not a number"},
      {SetField(good, 4, 2, "1.5.2"), "demo.csv: line 4: y '1.5.2' is not a number"},
      {SetField(good, 4, 2, "+-1"), "demo.csv: line 4: y '+-1' is not a number"},
      {SetField(good, 6, 1, "nan"), "demo.csv: line 6: x 'nan' is not finite"},
      {SetField(good, 6, 7, "-inf"), "demo.csv: line 6: qz '-inf' is not finite"},
      {SetField(good, 6, 3, "1e999"), "demo.csv: line 6: z '1e999' is out of range"},
      {SetField(good, 5, 0, "0.01"),
       "demo.csv: line 5: t: 0.01 s does not increase (the row before is at 0.01 s)"},
      {SetField(good, 5, 0, "0.005"), "demo.csv: line 5: t: 0.005 s does not increase"},
      {SetField(good, 5, 0, "0.03"),
       "demo.csv: line 5: t: 0.03 s is 0.02 s after the row before; rows are one control "
       "period (0.01 s +- 0.001 s) apart"},
      {SetField(good, 5, 0, "0.0188"), "demo.csv: line 5: t: 0.0188 s is 0.0088 s after"},
      {SetField(good, 3, 4, "0.9"),
       "demo.csv: line 3: qw..qz: the trunk quaternion has norm 0.9, not 1 (+- 0.001)"},
      {SetField(good, 7, 10, "1.03"), "demo.csv: line 7: FL_knee: "},
      {SetField(good, 7, 8, "-0.7"), "demo.csv: line 7: FL_roll: "},
      {SetField(good, 7, 19, "-1.5"), "demo.csv: line 7: HR_knee: "},
      {SetField(good, 4, 23, "2"), "demo.csv: line 4: HR_contact '2' is not 0 or 1"},
      {SetField(good, 4, 20, "true"), "demo.csv: line 4: FL_contact 'true' is not 0 or 1"},
      {SetField(good, 4, 20, "0.0"), "demo.csv: line 4: FL_contact '0.0' is not 0 or 1"},
      {good.substr(0, good.find('\n', good.find("t,x")) + 1),
       "demo.csv: line 3: no rows after the header"},
      {"", "demo.csv: line 1: no header"},
      {"# terrain: a\n", "demo.csv: line 2: no header"},
      {"# terrain: a\n" + good, "demo.csv: line 2: a second '# terrain:' line"},
      {"# note: \xC3\x28\n" + good, "demo.csv: line 1: the note is not UTF-8"},
  };
  for (const Case& c : cases) {
    auto r = Read(c.text);
    ASSERT_FALSE(r.ok()) << c.message;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(r.status().message().rfind(c.message, 0), 0u)
        << "got: " << r.status().message() << "\nwant: " << c.message;
  }
  // The joint limit messages carry CheckJointLimits' own words.
  auto knee = Read(SetField(good, 7, 10, "1.03"));
  EXPECT_NE(knee.status().message().find("knee"), std::string::npos) << knee.status().message();
  EXPECT_NE(knee.status().message().find("(+- 0.02)"), std::string::npos);
  // Within the tolerances: accepted.
  EXPECT_TRUE(Read(SetField(good, 7, 10, std::to_string(knee_limit + 0.015))).ok());
  EXPECT_TRUE(Read(SetField(good, 5, 0, "0.0209")).ok());
  EXPECT_TRUE(Read(SetField(good, 5, 0, "0.0191")).ok());
  EXPECT_TRUE(Read(SetField(good, 3, 4, "1.0009")).ok());
  EXPECT_TRUE(Read(SetField(good, 4, 2, "+0.5")).ok());
}

TEST(RecordingCheckTest, CheckRecordingNamesTheRow) {
  Recording r = FiveRows();
  EXPECT_TRUE(CheckRecording(r).ok());
  r.rows[3].q[JointIndex(kHL, kHipPitch)] = std::nan("");
  Status s = CheckRecording(r);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("row 3 (t 0.03 s): HL_pitch: nan is not finite", 0), 0u)
      << s.message();
  r = FiveRows();
  r.rows[4].t = r.rows[3].t;
  EXPECT_EQ(CheckRecording(r).message().rfind("row 4 (t 0.03 s): t: 0.03 s does not increase", 0),
            0u);
  EXPECT_FALSE(CheckRecording(Recording{}).ok());
}

Heightmap FlatMap(double height = 0.0) { return Heightmap(-0.5, -0.5, 0.02, 51, 51, height); }

TEST(RecordingCheckTest, FeetInContactMustBeOnTheTerrain) {
  Recording r = StandingRecording(std::vector<std::array<bool, kNumLegs>>(20, kAllDown));
  EXPECT_TRUE(CheckOnTerrain(r, FlatMap()).ok());
  // The feet rest on z = 0: a terrain 5 cm higher puts them inside it.
  Status s = CheckOnTerrain(r, FlatMap(0.05));
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("row 0 (t 0 s): FL is in contact 0.05 m below the terrain", 0), 0u)
      << s.message();
  // One row lifted 4.5 cm: that row is named; with its feet not in contact it passes.
  r.rows[7].trunk_position.z() += 0.045;
  s = CheckOnTerrain(r, FlatMap());
  EXPECT_EQ(s.message().rfind("row 7 (t 0.07 s): FL is in contact 0.045 m above the terrain "
                              "(tolerance 0.04 m)",
                              0),
            0u)
      << s.message();
  r.rows[7].contact = {false, false, false, false};
  EXPECT_TRUE(CheckOnTerrain(r, FlatMap()).ok());
  // Every foot 1 cm off: within 4 cm each, but 1 cm RMS is more than 6 mm.
  s = CheckOnTerrain(r, FlatMap(-0.01));
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message().rfind("the feet in contact are 0.01", 0), 0u) << s.message();
  EXPECT_NE(s.message().find(" m (RMS) off the terrain, more than 0.006 m; the most at row "),
            std::string::npos)
      << s.message();
  EXPECT_TRUE(CheckOnTerrain(r, FlatMap(-0.005)).ok());
  // A foot in contact beyond the map.
  Recording far = r;
  far.rows[12].trunk_position.x() += 0.6;
  s = CheckOnTerrain(far, FlatMap());
  EXPECT_EQ(s.message().rfind("row 12 (t 0.12 s): FL is in contact at (", 0), 0u) << s.message();
  EXPECT_NE(s.message().find("outside the terrain"), std::string::npos);
}

TEST(RecordingCheckTest, AFootOnAWallsEdgeCountsAsOnIt) {
  // An 8 cm step up at x >= 0 on a 5 mm grid; a ball resting on the step's edge with its centre
  // 8 mm out over the low side touches the corner, not the ground under its centre.
  Heightmap m(-0.5, -0.5, 0.005, 201, 201);
  for (int iy = 0; iy < m.ny(); ++iy) {
    for (int ix = 0; ix < m.nx(); ++ix) m.at(ix, iy) = m.NodePosition(ix, iy).x() >= 0 ? 0.08 : 0;
  }
  const double dx = 0.008;
  const Eigen::Vector3d on_edge(-dx, 0, 0.08 + std::sqrt(kFootRadius * kFootRadius - dx * dx));
  // Under its centre the ground is 8.6 cm lower than the ball's bottom; beside it, under the
  // ball, the top is within a few millimetres.
  EXPECT_GT(on_edge.z() - kFootRadius - m.Height(on_edge.x(), on_edge.y()), 0.07);
  EXPECT_NEAR(FootGap(m, on_edge), 0.0, 0.007);
  EXPECT_GE(FootGap(m, on_edge), -1e-9);
  // Flat ground: the centre's height less the radius, as before.
  EXPECT_NEAR(FootGap(m, Eigen::Vector3d(-0.2, 0, 0.03)), 0.03 - kFootRadius, 1e-12);
  // Pressed 5 mm into the top.
  EXPECT_NEAR(FootGap(m, Eigen::Vector3d(0.2, 0, 0.08 + kFootRadius - 0.005)), -0.005, 1e-12);
}

}  // namespace
}  // namespace trajlib::dog
