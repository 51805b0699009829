// Tests of storage/validate.cc: names, library records, trajectories and terrains.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "storage/store.h"

namespace trajlib::storage {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

testing::AssertionResult IsInvalid(const Status& status, const std::string& text) {
  if (status.code() != StatusCode::kInvalidArgument) {
    return testing::AssertionFailure() << "expected INVALID_ARGUMENT, got " << status.ToString();
  }
  if (status.message().find(text) == std::string::npos) {
    return testing::AssertionFailure()
           << "message '" << status.message() << "' does not contain '" << text << "'";
  }
  return testing::AssertionSuccess();
}

records::Library MazeLibrary() {
  records::Library library;
  library.set_name("maze-1");
  library.set_robot(records::ROBOT_MAZE);
  library.set_kind("trajectory");
  library.set_state_dim(4);
  library.set_action_dim(2);
  for (double w : {100.0, 100.0, 10.0, 10.0}) library.mutable_metric()->add_weights(w);
  return library;
}

records::Trajectory MazeTrajectory(int segments) {
  records::Trajectory t;
  t.set_state_dim(4);
  t.set_action_dim(2);
  for (int i = 0; i < segments * 4; ++i) t.add_states(0.25 * i);
  for (int i = 0; i < segments * 2; ++i) t.add_actions(-0.5 * i);
  return t;
}

TEST(ValidateLibraryNameTest, AcceptsAllowedBytes) {
  EXPECT_TRUE(ValidateLibraryName("a").ok());
  EXPECT_TRUE(ValidateLibraryName("Maze_2008.v1-final").ok());
  EXPECT_TRUE(ValidateLibraryName("_x").ok());
  EXPECT_TRUE(ValidateLibraryName("0").ok());
  EXPECT_TRUE(ValidateLibraryName(std::string(64, 'z')).ok());
}

TEST(ValidateLibraryNameTest, RejectsEmptyAndLong) {
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(""), "library name is empty"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(std::string(65, 'a')),
                        "library name has 65 bytes; at most 64"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(std::string(70, 'a')),
                        "library name has 70 bytes; at most 64"));
}

TEST(ValidateLibraryNameTest, RejectsBadBytesNamingThem) {
  EXPECT_TRUE(IsInvalid(ValidateLibraryName("abc def"), "byte 0x20 at position 3"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName("a/b"), "byte 0x2f at position 1"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName("caf\xc3\xa9"), "byte 0xc3 at position 3"));
  // The name is echoed with unprintable bytes escaped.
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(std::string("a\0b", 3)), "'a\\x00b'"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName("x\n"), "'x\\x0a'"));
}

TEST(ValidateLibraryNameTest, RejectsLeadingDotOrDash) {
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(".hidden"), "starts with '.'"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName("-rf"), "starts with '-'"));
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(".."), "starts with '.'"));
}

TEST(ValidateTrajectoryTest, AcceptsWholeSegments) {
  EXPECT_TRUE(ValidateTrajectory(MazeTrajectory(1), 4, 2).ok());
  records::Trajectory t = MazeTrajectory(3);
  for (double d : {0.0, 0.5, 2.0}) t.add_discounts(d);
  for (double p : {1.0, 0.0, 0.0}) t.add_penalties(p);
  EXPECT_TRUE(ValidateTrajectory(t, 4, 2).ok());
}

TEST(ValidateTrajectoryTest, RejectsWrongDimensions) {
  records::Trajectory t = MazeTrajectory(2);
  t.set_state_dim(12);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "state_dim is 4 but trajectory has 12"));
  t = MazeTrajectory(2);
  t.set_action_dim(3);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "action_dim is 2 but trajectory has 3"));
  // A library with no dimensions cannot hold anything (and must not divide by zero).
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(MazeTrajectory(1), 0, 2), "must be positive"));
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(MazeTrajectory(1), 4, 0), "must be positive"));
}

TEST(ValidateTrajectoryTest, RejectsPartialSegments) {
  records::Trajectory t = MazeTrajectory(2);
  t.add_states(1.0);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2),
                        "states has 9 values, not a whole number of segments of state_dim 4"));
  t = MazeTrajectory(2);
  t.add_actions(1.0);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2),
                        "actions has 5 values but 2 segments of action_dim 2 need 4"));
  t = MazeTrajectory(2);
  t.mutable_actions()->RemoveLast();
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "actions has 3 values"));
}

TEST(ValidateTrajectoryTest, RejectsEmpty) {
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(MazeTrajectory(0), 4, 2), "no segments"));
}

TEST(ValidateTrajectoryTest, RejectsPartialDiscountsAndPenalties) {
  records::Trajectory t = MazeTrajectory(3);
  t.add_discounts(0.1);
  t.add_discounts(0.1);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2),
                        "discounts has 2 values but the trajectory has 3 segments"));
  t = MazeTrajectory(3);
  for (int i = 0; i < 4; ++i) t.add_penalties(0);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2),
                        "penalties has 4 values but the trajectory has 3 segments"));
}

// Demonstrated steps ride in their trajectory, none or one per segment.
TEST(ValidateTrajectoryTest, RejectsBehavioursNotOnePerSegment) {
  records::Trajectory t = MazeTrajectory(3);
  for (int i = 0; i < 3; ++i) t.add_behaviours()->set_recording("demo.csv");
  EXPECT_TRUE(ValidateTrajectory(t, 4, 2).ok());
  t.add_behaviours();
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2),
                        "behaviours has 4 values but the trajectory has 3 segments"));
}

// A transferred step's origin rides in its trajectory likewise.
TEST(ValidateTrajectoryTest, RejectsTransfersNotOnePerSegment) {
  records::Trajectory t = MazeTrajectory(2);
  for (int i = 0; i < 2; ++i) t.add_transfers()->set_library("rocks");
  EXPECT_TRUE(ValidateTrajectory(t, 4, 2).ok());
  t.add_transfers();
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2),
                        "transfers has 3 values but the trajectory has 2 segments"));
}

TEST(ValidateTrajectoryTest, RejectsNonFiniteNamingTheIndex) {
  records::Trajectory t = MazeTrajectory(5);
  t.set_states(17, kNaN);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "states[17] is NaN"));
  t = MazeTrajectory(5);
  t.set_states(0, -kInf);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "states[0] is -inf"));
  t = MazeTrajectory(5);
  t.set_actions(9, kInf);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "actions[9] is inf"));
  t = MazeTrajectory(2);
  t.add_discounts(0);
  t.add_discounts(kInf);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "discounts[1] is inf"));
  t = MazeTrajectory(2);
  t.add_penalties(kNaN);
  t.add_penalties(0);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "penalties[0] is NaN"));
}

TEST(ValidateTrajectoryTest, RejectsNegativeDiscountOrPenalty) {
  records::Trajectory t = MazeTrajectory(3);
  for (double d : {0.0, 0.0, -0.5}) t.add_discounts(d);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "discounts[2] is -0.5; must be >= 0"));
  t = MazeTrajectory(3);
  for (double p : {0.0, -1e-300, 0.0}) t.add_penalties(p);
  EXPECT_TRUE(IsInvalid(ValidateTrajectory(t, 4, 2), "penalties[1] is -1e-300; must be >= 0"));
}

TEST(ValidateLibraryTest, AcceptsMazeAndDog) {
  EXPECT_TRUE(ValidateLibrary(MazeLibrary()).ok());
  records::Library dog;
  dog.set_name("dog");
  dog.set_robot(records::ROBOT_DOG);
  dog.set_state_dim(12);
  dog.set_action_dim(12);
  for (int i = 0; i < 12; ++i) dog.mutable_metric()->add_weights(1.0);
  dog.mutable_metric()->set_group_size(3);
  EXPECT_TRUE(ValidateLibrary(dog).ok());
  // No weights and group_size 0 mean unit weights, one group.
  records::Library plain = MazeLibrary();
  plain.clear_metric();
  EXPECT_TRUE(ValidateLibrary(plain).ok());
}

TEST(ValidateLibraryTest, RejectsBadName) {
  records::Library library = MazeLibrary();
  library.set_name("");
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "library name is empty"));
  library.set_name("a b");
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "0x20"));
}

TEST(ValidateLibraryTest, RejectsUnknownRobot) {
  records::Library library = MazeLibrary();
  library.set_robot(records::ROBOT_UNSPECIFIED);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library),
                        "library 'maze-1': robot ROBOT_UNSPECIFIED is not supported"));
  library.set_robot(static_cast<records::Robot>(7));
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "robot 7 is not supported"));
}

TEST(ValidateLibraryTest, RejectsDimensionsOutOfRange) {
  records::Library library = MazeLibrary();
  library.clear_metric();
  library.set_state_dim(0);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "state_dim is 0; must be 1..64"));
  library.set_state_dim(65);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "state_dim is 65; must be 1..64"));
  library.set_state_dim(64);
  EXPECT_TRUE(ValidateLibrary(library).ok());
  library.set_action_dim(0);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "action_dim is 0; must be 1..64"));
  library.set_action_dim(1000);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "action_dim is 1000; must be 1..64"));
}

TEST(ValidateLibraryTest, RejectsBadWeights) {
  records::Library library = MazeLibrary();
  library.mutable_metric()->add_weights(1.0);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "metric has 5 weights but state_dim is 4"));
  for (double bad : {0.0, -1.0, kNaN, kInf}) {
    library = MazeLibrary();
    library.mutable_metric()->set_weights(2, bad);
    EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "metric weights[2] is")) << bad;
    EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "must be finite and > 0")) << bad;
  }
}

TEST(ValidateLibraryTest, RejectsGroupSizeNotDividingStateDim) {
  records::Library library = MazeLibrary();
  library.mutable_metric()->set_group_size(3);
  EXPECT_TRUE(
      IsInvalid(ValidateLibrary(library), "metric group_size 3 does not divide state_dim 4"));
  library.mutable_metric()->set_group_size(2);
  EXPECT_TRUE(ValidateLibrary(library).ok());
  library.mutable_metric()->set_group_size(4);
  EXPECT_TRUE(ValidateLibrary(library).ok());
  library.mutable_metric()->set_group_size(8);
  EXPECT_TRUE(IsInvalid(ValidateLibrary(library), "group_size 8 does not divide"));
}

records::Terrain Terrain(uint32_t nx = 4, uint32_t ny = 3) {
  records::Terrain t;
  t.set_name("rocks-3");
  t.set_x0(-0.5);
  t.set_y0(0.25);
  t.set_resolution(0.005);
  t.set_nx(nx);
  t.set_ny(ny);
  for (uint32_t i = 0; i < nx * ny; ++i) t.add_heights(0.01f * static_cast<float>(i));
  return t;
}

TEST(ValidateTerrainTest, AcceptsAGrid) {
  EXPECT_TRUE(ValidateTerrain(Terrain()).ok());
  EXPECT_TRUE(ValidateTerrain(Terrain(2, 2)).ok());
  records::Terrain t = Terrain();
  t.set_resolution(1.0);  // the coarsest allowed
  EXPECT_TRUE(ValidateTerrain(t).ok());
  EXPECT_TRUE(ValidateTerrainName("flat.v2").ok());
}

TEST(ValidateTerrainTest, RejectsBadNameSayingTerrain) {
  EXPECT_TRUE(IsInvalid(ValidateTerrainName(""), "terrain name is empty"));
  EXPECT_TRUE(IsInvalid(ValidateTerrainName(std::string(65, 'a')),
                        "terrain name has 65 bytes; at most 64"));
  records::Terrain t = Terrain();
  t.set_name("rocks 3");
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "terrain name 'rocks 3' has byte 0x20 at position 5"));
  t.set_name(".rocks");
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "terrain name '.rocks' starts with '.'"));
  // Library names still say library.
  EXPECT_TRUE(IsInvalid(ValidateLibraryName(""), "library name is empty"));
}

TEST(ValidateTerrainTest, RejectsResolutionOutOfRange) {
  for (double bad : {0.0, -0.005, 1.5, kNaN, kInf, 1.4e-136, 9e-5}) {
    records::Terrain t = Terrain();
    t.set_resolution(bad);
    EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "terrain 'rocks-3': resolution is ")) << bad;
    EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "must be finite and in [1e-04, 1] m")) << bad;
  }
  records::Terrain t = Terrain();
  t.set_resolution(1.5);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "resolution is 1.5"));
}

// The records' text is protobuf strings: bytes that are not UTF-8 would be stored with a logged
// error and then refused when read back, the library "damaged".
TEST(ValidateTextTest, RecordTextMustBeUtf8) {
  records::Library lib;
  lib.set_name("maze");
  lib.set_robot(records::ROBOT_MAZE);
  lib.set_state_dim(4);
  lib.set_action_dim(2);
  lib.set_description("Gel\xc3\xa4nde");  // UTF-8
  EXPECT_TRUE(ValidateLibrary(lib).ok()) << ValidateLibrary(lib).ToString();
  lib.set_description("Gel\xe4nde");  // Latin-1
  EXPECT_TRUE(IsInvalid(ValidateLibrary(lib),
                        "library 'maze': description is not UTF-8 (byte 0xe4 at position 3)"));
  lib.set_description("");
  lib.set_kind("step\xff");
  EXPECT_TRUE(IsInvalid(ValidateLibrary(lib), "kind is not UTF-8 (byte 0xff at position 4)"));
  lib.set_kind("step");
  lib.set_environment_id("\xc0\xaf");  // an overlong '/'
  EXPECT_TRUE(IsInvalid(ValidateLibrary(lib), "environment_id is not UTF-8"));
  records::Terrain t = Terrain();
  t.set_source("/home/me/gel\xe4nde.pcd");
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "terrain 'rocks-3': source is not UTF-8 (byte 0xe4"));
  t.set_source(std::string(1000, 'a'));  // a long path is fine
  EXPECT_TRUE(ValidateTerrain(t).ok());
}

TEST(ValidateTerrainTest, RejectsAnOriginFarAwayAndASideTooLong) {
  records::Terrain t = Terrain();
  t.set_x0(1e17);  // x += 0.02 would not move x there
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "x0 is 1e+17 m; must be within 1e+06 m of 0"));
  t = Terrain();
  t.set_y0(-2e6);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "y0 is -2e+06 m; must be within"));
  t = Terrain();
  t.set_x0(-1e6);  // at the bound
  EXPECT_TRUE(ValidateTerrain(t).ok());
  // 21 m along x at 1 m; 20 m is the most.
  t = Terrain(22, 2);
  t.set_resolution(1.0);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "it is 21 m long along x; at most 20 m"));
  t = Terrain(21, 2);
  t.set_resolution(1.0);
  EXPECT_TRUE(ValidateTerrain(t).ok());
  t = Terrain(2, 30);
  t.set_resolution(1.0);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "it is 29 m long along y"));
}

TEST(ValidateTerrainTest, RejectsNonFiniteOrigin) {
  records::Terrain t = Terrain();
  t.set_x0(kNaN);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "x0 is not finite (NaN)"));
  t = Terrain();
  t.set_y0(-kInf);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "y0 is not finite (-inf)"));
}

TEST(ValidateTerrainTest, RejectsSmallOrHugeGrids) {
  EXPECT_TRUE(IsInvalid(ValidateTerrain(Terrain(1, 3)), "nx is 1; must be >= 2"));
  EXPECT_TRUE(IsInvalid(ValidateTerrain(Terrain(3, 0)), "ny is 0; must be >= 2"));
  // Checked before the heights, so no 64 MB are needed to test it.
  records::Terrain t = Terrain();
  t.set_nx(4001);
  t.set_ny(4000);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "nx * ny is 16004000 nodes; at most 16000000"));
  t.set_nx(0xffffffffu);
  t.set_ny(0xffffffffu);  // the product does not wrap around
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "nx * ny is 18446744065119617025 nodes"));
}

TEST(ValidateTerrainTest, RejectsHeightsNotMatchingTheGrid) {
  records::Terrain t = Terrain();
  t.mutable_heights()->RemoveLast();
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "heights has 11 values but nx * ny is 12"));
  t = Terrain();
  t.add_heights(0);
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "heights has 13 values but nx * ny is 12"));
}

TEST(ValidateTerrainTest, RejectsNonFiniteHeightsNamingTheFirst) {
  records::Terrain t = Terrain(40, 40);
  t.set_heights(1234, std::numeric_limits<float>::quiet_NaN());
  t.set_heights(1500, std::numeric_limits<float>::infinity());
  EXPECT_TRUE(
      IsInvalid(ValidateTerrain(t), "terrain 'rocks-3': heights[1234] is not finite (NaN)"));
  t = Terrain();
  t.set_heights(0, -std::numeric_limits<float>::infinity());
  EXPECT_TRUE(IsInvalid(ValidateTerrain(t), "heights[0] is not finite (-inf)"));
}

}  // namespace
}  // namespace trajlib::storage
