// Tests of library file reading: maze CSV parsing and protobuf round trips.
#include "clients/cli/library_file.h"

#include <gtest/gtest.h>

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
      {"trajectory,x,y,dx,dy,fx,fy\n1,0,0,0,0,1e999,0\n", "line 2: fx '1e999' is not a number"},
      {"trajectory,x,y,dx,dy,fx,fy\n1,inf,0,0,0,0,0\n", "line 2: x is not finite"},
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
}

}  // namespace
}  // namespace trajlib::cli
