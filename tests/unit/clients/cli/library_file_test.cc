// Tests of library file reading: maze CSV parsing and protobuf round trips.
#include "clients/cli/library_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/server_process.h"

namespace trajlib::cli {
namespace {

StatusOr<records::LibraryFile> Parse(const std::string& text) {
  std::istringstream in(text);
  return ParseMazeCsv(in);
}

TEST(MazeCsvTest, GroupsConsecutiveRowsIntoTrajectories) {
  auto f = Parse(
      "trajectory,x,y,dx,dy,fx,fy\n"
      "# a comment\n"
      "a,0,0,0,0,0.001,0\n"
      "a, 0.01 ,0,0.1,0,0.002,0\r\n"
      "\n"
      "b,0.1,0.1,0,0,0,-0.003\n");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->library().robot(), records::ROBOT_MAZE);
  ASSERT_EQ(f->trajectories_size(), 2);
  EXPECT_EQ(f->trajectories(0).states_size(), 8);
  EXPECT_EQ(f->trajectories(0).actions_size(), 4);
  EXPECT_DOUBLE_EQ(f->trajectories(0).states(4), 0.01);
  EXPECT_DOUBLE_EQ(f->trajectories(1).actions(1), -0.003);
  EXPECT_EQ(f->trajectories(1).origin(), records::ORIGIN_IMPORT);
}

TEST(MazeCsvTest, RejectsWithLineAndReason) {
  const std::pair<std::string, std::string> cases[] = {
      {"", "line 1: the file is empty"},
      {"x,y\n", "line 1: the header must be"},
      {"trajectory,x,y,dx,dy,fx,fy\n", "no state/action rows"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0\n", "line 2: expected 7 fields, found 6"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0,0,0\n", "line 2: expected 7 fields, found 8"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0,\n", "line 2: fy '' is not a number"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,1e999,0\n", "line 2: fx '1e999' is out of range"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,1e-999,0\n", "line 2: fx '1e-999' is out of range"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,inf,0,0,0,0,0\n", "line 2: x 'inf' is not finite"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,0x10,0,0,0,0,0\n", "line 2: x '0x10' is not a number"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,++1,0,0,0,0,0\n", "line 2: x '++1' is not a number"},
      {"trajectory,x,y,dx,dy,fx,fy\n\"run,1\",0,0,0,0,0,0\n",
       "line 2: quoted fields are not supported"},
      {"trajectory,x,y,dx,dy,fx,fy\n\xffrun,0,0,0,0,0,0\n",
       "line 2: the trajectory label is not valid UTF-8"},
      {"trajectory,x,y,dx,dy,fx,fy\n,0,0,0,0,0,0\n", "line 2: empty trajectory label"},
      {"trajectory,x,y,dx,dy,fx,fy\na,0,0,0,0,0,0\nb,0,0,0,0,0,0\na,0,0,0,0,0,0\n",
       "line 4: trajectory 'a' continues after another trajectory began"},
  };
  for (const auto& [text, expected] : cases) {
    auto f = Parse(text);
    ASSERT_FALSE(f.ok()) << text;
    EXPECT_EQ(f.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(f.status().message().find(expected), std::string::npos)
        << "got: " << f.status().message() << "\nwanted: " << expected;
  }
}

// Names and notes survive export and re-import: each trajectory keeps its label, and its note
// travels as "# note:" lines (comments to older readers).
TEST(MazeCsvTest, LabelsAndNotesSurviveExportAndReimport) {
  std::istringstream in(
      "trajectory,x,y,dx,dy,fx,fy\n"
      "run1,0,0,0,0,0.001,0\n"
      "run1,0.01,0,0.1,0,0.002,0\n"
      "# note: alice, run 3  \n"
      "# note: second line \\n with a tab\\t and C:\\\\x and \\q\n"
      "run2,0.1,0.1,0,0,0,-0.003\n");
  auto f = ParseMazeCsv(in, "runs.csv");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  ASSERT_EQ(f->trajectories_size(), 2);
  EXPECT_EQ(f->trajectories(0).label(), "run1");
  EXPECT_EQ(f->trajectories(0).note(), "runs.csv, trajectory run1");
  EXPECT_EQ(f->trajectories(1).label(), "run2");
  const std::string note = "alice, run 3  \nsecond line \n with a tab\t and C:\\x and \\q";
  EXPECT_EQ(f->trajectories(1).note(), note);

  // Written out: the labels, the notes; read back: the same, number for number.
  records::LibraryFile file = *f;
  file.mutable_trajectories(0)->set_id(7);
  file.mutable_trajectories(1)->set_id(8);
  std::ostringstream out;
  ASSERT_TRUE(WriteMazeCsv(file, out).ok());
  const std::string text = out.str();
  EXPECT_NE(text.find("\n# note: runs.csv, trajectory run1\nrun1,0,0,0,0,0.001,0\n"),
            std::string::npos)
      << text;
  EXPECT_EQ(text.find("t7"), std::string::npos) << text;
  std::istringstream again(text);
  auto back = ParseMazeCsv(again, "export.csv");
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->trajectories_size(), 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(back->trajectories(k).label(), f->trajectories(k).label());
    EXPECT_EQ(back->trajectories(k).note(), f->trajectories(k).note());
    EXPECT_EQ(back->trajectories(k).states().size(), f->trajectories(k).states().size());
    for (int i = 0; i < back->trajectories(k).states_size(); ++i) {
      EXPECT_EQ(back->trajectories(k).states(i), f->trajectories(k).states(i));
    }
  }

  // No label, a label a CSV row cannot hold, a label taken: "t<id>"; no note: no note line.
  file.mutable_trajectories(0)->clear_label();
  file.mutable_trajectories(0)->clear_note();
  file.mutable_trajectories(1)->set_label("a,b");
  records::Trajectory* third = file.add_trajectories();
  *third = file.trajectories(1);
  third->set_id(9);
  third->set_label("t7");
  records::Trajectory* fourth = file.add_trajectories();
  *fourth = file.trajectories(1);
  fourth->set_id(7);
  fourth->set_label("t7");
  std::ostringstream out2;
  ASSERT_TRUE(WriteMazeCsv(file, out2).ok());
  std::istringstream again2(out2.str());
  auto back2 = ParseMazeCsv(again2);
  ASSERT_TRUE(back2.ok()) << back2.status().ToString() << "\n" << out2.str();
  ASSERT_EQ(back2->trajectories_size(), 4) << out2.str();
  EXPECT_EQ(back2->trajectories(0).label(), "t7");
  EXPECT_EQ(back2->trajectories(0).note(), "csv trajectory t7");
  EXPECT_EQ(back2->trajectories(1).label(), "t8");
  EXPECT_EQ(back2->trajectories(2).label(), "t9");
  EXPECT_EQ(back2->trajectories(3).label(), "t7-2");
}

TEST(MazeCsvTest, ANoteLineBelongsBeforeATrajectory) {
  const std::pair<std::string, std::string> cases[] = {
      {"trajectory,x,y,dx,dy,fx,fy\na,0,0,0,0,0,0\n# note: x\na,0,0,0,0,0,0\n",
       "line 3: a '# note:' line belongs right before a trajectory's first row"},
      {"trajectory,x,y,dx,dy,fx,fy\na,0,0,0,0,0,0\n# note: x\n",
       "line 3: a '# note:' line with no trajectory after it"},
      {"trajectory,x,y,dx,dy,fx,fy\n# note: \xff\na,0,0,0,0,0,0\n",
       "line 2: the note is not valid UTF-8"},
      {"trajectory,x,y,dx,dy,fx,fy\n# note: " + std::string(1100, 'n') + "\na,0,0,0,0,0,0\n",
       "line 2: the note has 1100 bytes; at most 1024"},
      {"trajectory,x,y,dx,dy,fx,fy\n" + std::string(130, 'l') + ",0,0,0,0,0,0\n",
       "line 2: the trajectory label has 130 bytes; at most 128"},
  };
  for (const auto& [text, expected] : cases) {
    auto f = Parse(text);
    ASSERT_FALSE(f.ok()) << text;
    EXPECT_NE(f.status().message().find(expected), std::string::npos)
        << "got: " << f.status().message() << "\nwanted: " << expected;
  }
  // Before the header, a note is the first trajectory's.
  auto f = Parse("# note: from the top\ntrajectory,x,y,dx,dy,fx,fy\na,0,0,0,0,0,0\n");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->trajectories(0).note(), "from the top");
}

TEST(MazeCsvTest, AByteOrderMarkAndALeadingPlusAreRead) {
  auto f = Parse("\xEF\xBB\xBFtrajectory,x,y,dx,dy,fx,fy\na,+0.5,0,0,0,0,0\n");
  ASSERT_TRUE(f.ok()) << f.status().ToString();
  EXPECT_EQ(f->trajectories(0).states(0), 0.5);
}

TEST(ParseNumberTest, TheRulesOfCsvFieldsAndStates) {
  EXPECT_EQ(ParseNumber(" -1.5e-3 ").value(), -1.5e-3);
  EXPECT_EQ(ParseNumber("+2").value(), 2.0);
  EXPECT_EQ(ParseNumber("").status().message(), "'' is not a number");
  EXPECT_EQ(ParseNumber("0x10").status().message(), "'0x10' is not a number");
  EXPECT_EQ(ParseNumber("+-1").status().message(), "'+-1' is not a number");
  EXPECT_EQ(ParseNumber("1e400").status().message(), "'1e400' is out of range");
  EXPECT_EQ(ParseNumber("nan").status().message(), "'nan' is not finite");
}

TEST(Utf8Test, ValidatesAndSanitises) {
  EXPECT_TRUE(IsValidUtf8("plain"));
  EXPECT_TRUE(IsValidUtf8("K\xC3\xA4se \xE2\x82\xAC \xF0\x9F\x90\x95"));
  EXPECT_FALSE(IsValidUtf8("bad\xff"));
  EXPECT_FALSE(IsValidUtf8("\xC0\xAF"));      // overlong '/'
  EXPECT_FALSE(IsValidUtf8("\xED\xA0\x80"));  // a surrogate
  EXPECT_FALSE(IsValidUtf8("\xE2\x82"));      // cut short
  EXPECT_EQ(SanitizedUtf8("bad\xff.csv", 100), "bad?.csv");
  EXPECT_EQ(SanitizedUtf8("\xE2\x82\xAC\xE2\x82\xAC", 4), "\xE2\x82\xAC");  // whole characters
}

TEST(LibraryFileTest, ExportsAreCountedAndReadBackOnlyWhole) {
  trajlib::testing::TempDir dir;
  records::LibraryFile file;
  file.mutable_library()->set_name("x");
  file.mutable_library()->set_robot(records::ROBOT_MAZE);
  for (int k = 1; k <= 2; ++k) {
    records::Trajectory* t = file.add_trajectories();
    t->set_id(k);
    t->set_state_dim(4);
    t->set_action_dim(2);
    for (double v : {0.1 * k, 0.2, 1.0 / 3.0, 0.0}) t->add_states(v);
    for (double v : {0.001, -0.002}) t->add_actions(v);
  }
  const std::string pb = dir.path() + "/x.pb";
  ASSERT_TRUE(WriteLibraryFile(file, pb).ok());
  auto whole = ReadLibraryFile(pb);
  ASSERT_TRUE(whole.ok()) << whole.status().ToString();
  EXPECT_EQ(whole->library().file_trajectories(), 2u);
  // Cut at the start of the second trajectory: protobuf parses it, the count refuses it.
  std::string bytes = testing::Slurp(pb);
  records::LibraryFile first_only = *whole;
  first_only.mutable_trajectories()->RemoveLast();
  const size_t cut = first_only.ByteSizeLong();
  ASSERT_LT(cut, bytes.size());
  {
    std::ofstream out(dir.path() + "/cut.pb", std::ios::binary);
    out << bytes.substr(0, cut);
  }
  auto refused = ReadLibraryFile(dir.path() + "/cut.pb");
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("cut short: it holds 1 of its 2"), std::string::npos)
      << refused.status().message();
  // Empty and header-less files.
  { std::ofstream empty(dir.path() + "/empty.pb"); }
  EXPECT_EQ(ReadLibraryFile(dir.path() + "/empty.pb").status().message(),
            dir.path() + "/empty.pb: the file is empty");
  EXPECT_EQ(ReadLibraryFile(dir.path()).status().code(), StatusCode::kInvalidArgument);

  // A .csv export is the maze CSV, and reads back to the same numbers.
  const std::string csv = dir.path() + "/x.csv";
  ASSERT_TRUE(WriteLibraryFile(file, csv).ok());
  auto back = ReadLibraryFile(csv);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_EQ(back->trajectories_size(), 2);
  EXPECT_EQ(back->trajectories(0).states(2), 1.0 / 3.0);
  EXPECT_EQ(back->trajectories(1).actions(1), -0.002);
  records::LibraryFile dog = file;
  dog.mutable_library()->set_robot(records::ROBOT_DOG);
  EXPECT_EQ(WriteLibraryFile(dog, dir.path() + "/dog.csv").code(), StatusCode::kInvalidArgument);

  // A refused write leaves the earlier file whole and no temporary behind.
  EXPECT_EQ(WriteLibraryFile(dog, csv).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(ReadLibraryFile(csv).ok());
  EXPECT_EQ(ReadLibraryFile(csv)->trajectories_size(), 2);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

TEST(LibraryFileTest, ProtobufRoundTripAndErrors) {
  trajlib::testing::TempDir dir;
  records::LibraryFile file;
  file.mutable_library()->set_name("x");
  file.mutable_library()->set_robot(records::ROBOT_DOG);
  file.add_trajectories()->add_states(1.5);
  ASSERT_TRUE(WriteLibraryFile(file, dir.path() + "/x.pb").ok());
  auto back = ReadLibraryFile(dir.path() + "/x.pb");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->library().robot(), records::ROBOT_DOG);
  EXPECT_EQ(back->trajectories(0).states(0), 1.5);
  EXPECT_EQ(ReadLibraryFile(dir.path() + "/missing.pb").status().code(), StatusCode::kNotFound);
  EXPECT_EQ(WriteLibraryFile(file, dir.path() + "/no/such/dir/x.pb").code(), StatusCode::kIo);
  {
    std::ofstream junk(dir.path() + "/junk.pb", std::ios::binary);
    junk << "\xff\xff\xff\xff\x0f";
  }
  EXPECT_EQ(ReadLibraryFile(dir.path() + "/junk.pb").status().code(), StatusCode::kInvalidArgument);
  {
    std::ofstream csv(dir.path() + "/lib.txt");  // CSV recognised by its header
    csv << "trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,0,0\n";
  }
  auto csv = ReadLibraryFile(dir.path() + "/lib.txt");
  ASSERT_TRUE(csv.ok()) << csv.status().ToString();
  EXPECT_EQ(csv->trajectories_size(), 1);
  EXPECT_EQ(csv->trajectories(0).note(), "lib.txt, trajectory 1");  // which file it came from
}

// A protobuf string field that is not UTF-8 fails the parse; protobuf says so in a log line of
// its own, which the error now carries instead (the command's one line on stderr stays one).
TEST(LibraryFileTest, WhyAProtobufFileFailsIsInTheErrorNotOnStderr) {
  trajlib::testing::TempDir dir;
  {
    // Field 2 (trajectories) holding field 10 (note) with the bytes ff fe: written by hand, as
    // protobuf would not write them.
    std::ofstream pb(dir.path() + "/bad-note.pb", std::ios::binary);
    pb << std::string("\x0a\x00\x12\x04\x52\x02\xff\xfe", 8);
  }
  ::testing::internal::CaptureStderr();
  auto f = ReadLibraryFile(dir.path() + "/bad-note.pb");
  const std::string logged = ::testing::internal::GetCapturedStderr();
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find(
                "String field 'trajlib.records.Trajectory.note' contains invalid UTF-8 data"),
            std::string::npos)
      << f.status().ToString();
  EXPECT_EQ(logged, "");
}

}  // namespace
}  // namespace trajlib::cli
