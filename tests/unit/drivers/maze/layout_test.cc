// Tests of maze layouts: the BRIO boards, every documented parse error, the JSON round trip.
#include "drivers/maze/layout.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "drivers/maze/cspace_grid.h"
#include "tests/support/dds_env.h"

namespace trajlib::maze {
namespace {

using nlohmann::json;

std::string DataFile(const std::string& name) {
  return trajlib::testing::SourceDir() + "/drivers/maze/data/" + name;
}

// A small valid board: a wall up from the bottom edge between start and goal, one hole.
json BaseLayout() {
  return json::parse(R"({
    "name": "test", "description": "a test board", "units": "m",
    "board": {"width": 0.2, "height": 0.1},
    "ball_radius": 0.00635, "wall_radius": 0.0025,
    "walls": [[0.1, 0.0, 0.1, 0.05], [0.02, 0.08, 0.05, 0.08]],
    "holes": [[0.15, 0.07, 0.0075], [0.05, 0.05, 0.0075]],
    "start": [0.03, 0.03],
    "goal": {"center": [0.17, 0.03], "radius": 0.008},
    "waypoints": [[0.03, 0.03], [0.1, 0.075], [0.17, 0.03]]
  })");
}

StatusOr<Layout> Parse(const json& j) { return ParseLayout(j.dump(), "t.json"); }

// The layout must be rejected as an invalid argument with exactly this message.
void ExpectError(const json& j, const std::string& message) {
  const StatusOr<Layout> l = Parse(j);
  ASSERT_FALSE(l.ok()) << "accepted, expected: " << message;
  EXPECT_EQ(l.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(l.status().message(), "t.json: " + message);
}

void ExpectSameLayout(const Layout& a, const Layout& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.ball_radius, b.ball_radius);
  EXPECT_EQ(a.wall_radius, b.wall_radius);
  ASSERT_EQ(a.walls.size(), b.walls.size());
  for (size_t i = 0; i < a.walls.size(); ++i) {
    EXPECT_EQ(a.walls[i].a, b.walls[i].a) << i;
    EXPECT_EQ(a.walls[i].b, b.walls[i].b) << i;
  }
  ASSERT_EQ(a.holes.size(), b.holes.size());
  for (size_t i = 0; i < a.holes.size(); ++i) {
    EXPECT_EQ(a.holes[i].center, b.holes[i].center) << i;
    EXPECT_EQ(a.holes[i].radius, b.holes[i].radius) << i;
  }
  EXPECT_EQ(a.start, b.start);
  EXPECT_EQ(a.goal_center, b.goal_center);
  EXPECT_EQ(a.goal_radius, b.goal_radius);
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
  for (size_t i = 0; i < a.waypoints.size(); ++i) EXPECT_EQ(a.waypoints[i], b.waypoints[i]) << i;
}

// Reachable as ParseLayout defines it: the start's cell or one next to it has a finite distance.
bool GoalReachableFromStart(const Layout& l) {
  const CSpaceGrid grid = CSpaceGrid::Create(l).value();
  const Eigen::Vector2i c = grid.CellOf(l.start);
  for (int dr = -1; dr <= 1; ++dr) {
    for (int dc = -1; dc <= 1; ++dc) {
      if (std::isfinite(grid.DistanceToGoal(grid.CenterOf(c.x() + dc, c.y() + dr)))) return true;
    }
  }
  return false;
}

json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

struct BrioBoard {
  const char* file;
  const char* name;
  size_t walls;
  size_t holes;
};
constexpr BrioBoard kBrioBoards[] = {{"brio-8-holes.json", "brio-8-holes", 32, 8},
                                     {"brio-40-holes.json", "brio-40-holes", 53, 40}};

// brio-8-holes loads as measured. brio-40-holes does not: with 12.7 mm marbles and 5 mm walls
// the marble's centre needs 2 x 8.85 = 17.7 mm between two inner walls' centrelines, and eleven
// doorways on the player's path are 15-17 mm (walls[33]-walls[34] in front of the goal pocket
// among them). It fails the reachability check and nothing else: with 1 mm thick walls the
// same file loads. When its data are corrected this test fails; then check it loads as well.
TEST(LayoutTest, BrioBoardsAsMeasured) {
  for (const BrioBoard& b : kBrioBoards) {
    SCOPED_TRACE(b.file);
    const StatusOr<Layout> measured = LoadLayout(DataFile(b.file));
    if (std::string(b.file) == "brio-8-holes.json") {
      ASSERT_TRUE(measured.ok()) << measured.status().ToString();
      EXPECT_TRUE(GoalReachableFromStart(*measured));
    } else {
      ASSERT_FALSE(measured.ok());
      EXPECT_EQ(measured.status().code(), StatusCode::kInvalidArgument);
      EXPECT_EQ(measured.status().message(),
                DataFile(b.file) + ": goal is unreachable from the start in configuration space");
    }

    json j = ReadJsonFile(DataFile(b.file));
    j["wall_radius"] = 0.0005;
    const StatusOr<Layout> l = ParseLayout(j.dump(), b.file);
    ASSERT_TRUE(l.ok()) << l.status().ToString();
    EXPECT_EQ(l->name, b.name);
    EXPECT_EQ(l->walls.size(), b.walls);
    EXPECT_EQ(l->holes.size(), b.holes);
    EXPECT_EQ(l->width, 0.276);
    EXPECT_EQ(l->height, 0.231);
    EXPECT_EQ(l->ball_radius, 0.00635);
    EXPECT_EQ(l->goal_radius, 0.008);
    EXPECT_TRUE(GoalReachableFromStart(*l));
  }
}

// The maze B the experiments use: brio-40-holes with 1 mm walls, every other value the same.
TEST(LayoutTest, BrioFortyHolesThinIsMazeBWithThinWalls) {
  const StatusOr<Layout> thin = LoadLayout(DataFile("brio-40-holes-thin.json"));
  ASSERT_TRUE(thin.ok()) << thin.status().ToString();
  EXPECT_TRUE(GoalReachableFromStart(*thin));
  EXPECT_EQ(thin->wall_radius, 0.0005);
  json measured = ReadJsonFile(DataFile("brio-40-holes.json"));
  json derived = ReadJsonFile(DataFile("brio-40-holes-thin.json"));
  for (const char* field : {"board", "ball_radius", "walls", "holes", "start", "goal"}) {
    EXPECT_EQ(derived[field], measured[field]) << field;
  }
}

TEST(LayoutTest, BrioEightHolesValues) {
  json j = ReadJsonFile(DataFile("brio-8-holes.json"));
  j["wall_radius"] = 0.0005;  // see BrioBoardsAsMeasured
  const StatusOr<Layout> l = ParseLayout(j.dump(), "brio-8-holes.json");
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_EQ(l->start, Eigen::Vector2d(0.1405, 0.222));
  EXPECT_EQ(l->goal_center, Eigen::Vector2d(0.0935, 0.007));
  EXPECT_EQ(l->walls[31].a, Eigen::Vector2d(0.2135, 0.0));
  EXPECT_EQ(l->walls[31].b, Eigen::Vector2d(0.2135, 0.0295));
  EXPECT_EQ(l->holes[7].center, Eigen::Vector2d(0.2415, 0.055));
  EXPECT_EQ(l->holes[7].radius, 0.0075);
  EXPECT_EQ(l->waypoints.size(), 37u);
  EXPECT_EQ(l->waypoints.back(), l->goal_center);
}

TEST(LayoutTest, BaseLayoutIsValid) {
  const StatusOr<Layout> l = Parse(BaseLayout());
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_EQ(l->walls.size(), 2u);
  EXPECT_EQ(l->walls[0].b, Eigen::Vector2d(0.1, 0.05));
  EXPECT_EQ(l->holes[1].center, Eigen::Vector2d(0.05, 0.05));
  EXPECT_EQ(l->holes[1].radius, 0.0075);
  EXPECT_EQ(l->waypoints.size(), 3u);
}

// Each simulated step and A* expansion looks at every wall and hole: their number is bounded.
TEST(LayoutTest, RefusesMoreWallsOrHolesThanItsBounds) {
  json walls = BaseLayout();
  for (size_t i = 0; i < kMaxLayoutWalls; ++i) walls["walls"].push_back({0.19, 0.09, 0.19, 0.095});
  ExpectError(walls, "502 walls and 2 holes: at most 500 walls and 400 holes");
  json holes = BaseLayout();
  for (size_t i = 0; i < kMaxLayoutHoles; ++i) holes["holes"].push_back({0.19, 0.095, 0.001});
  ExpectError(holes, "2 walls and 402 holes: at most 500 walls and 400 holes");
}

TEST(LayoutTest, SameBoardComparesWhatPlanningSees) {
  const Layout a = Parse(BaseLayout()).value();
  Layout b = a;
  b.name = "renamed";
  b.description = "another text";
  b.waypoints.clear();
  EXPECT_TRUE(SameBoard(a, b));
  EXPECT_TRUE(SameBoard(a, ParseLayout(LayoutToJson(a), "again").value()));
  b = a;
  b.holes[1].radius += 1e-6;
  EXPECT_FALSE(SameBoard(a, b));
  b = a;
  b.walls.pop_back();
  EXPECT_FALSE(SameBoard(a, b));
  b = a;
  b.walls[0].b.y() += 0.001;
  EXPECT_FALSE(SameBoard(a, b));
  b = a;
  b.goal_radius = 0.01;
  EXPECT_FALSE(SameBoard(a, b));
}

TEST(LayoutTest, OptionalFieldsMayBeLeftOut) {
  json j = BaseLayout();
  j.erase("description");
  j.erase("units");
  j.erase("waypoints");
  const StatusOr<Layout> l = Parse(j);
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  EXPECT_EQ(l->description, "");
  EXPECT_TRUE(l->waypoints.empty());
}

TEST(LayoutTest, IntegersAreNumbers) {
  json j = BaseLayout();
  j["walls"][0] = {0, 0, 0, 0};  // a degenerate wall in the corner, written as integers
  EXPECT_TRUE(Parse(j).ok());
}

TEST(LayoutTest, AllWallsAppendsTheFourEdges) {
  const StatusOr<Layout> l = Parse(BaseLayout());
  ASSERT_TRUE(l.ok());
  const std::vector<Wall> all = l->AllWalls();
  ASSERT_EQ(all.size(), 6u);
  EXPECT_EQ(all[0].a, l->walls[0].a);
  EXPECT_EQ(all[1].b, l->walls[1].b);
  EXPECT_EQ(all[2].a, Eigen::Vector2d(0, 0));
  EXPECT_EQ(all[2].b, Eigen::Vector2d(0.2, 0));
  EXPECT_EQ(all[3].b, Eigen::Vector2d(0.2, 0.1));
  EXPECT_EQ(all[4].b, Eigen::Vector2d(0, 0.1));
  EXPECT_EQ(all[5].b, Eigen::Vector2d(0, 0));
}

TEST(LayoutTest, MissingFieldsAreNamed) {
  for (const char* key :
       {"name", "board", "ball_radius", "wall_radius", "walls", "holes", "start", "goal"}) {
    json j = BaseLayout();
    j.erase(key);
    ExpectError(j, std::string(key) + " is missing");
  }
  for (const char* key : {"width", "height"}) {
    json j = BaseLayout();
    j["board"].erase(key);
    ExpectError(j, std::string("board.") + key + " is missing");
  }
  for (const char* key : {"center", "radius"}) {
    json j = BaseLayout();
    j["goal"].erase(key);
    ExpectError(j, std::string("goal.") + key + " is missing");
  }
}

TEST(LayoutTest, WrongTypesAreNamed) {
  json j = BaseLayout();
  j["walls"][1][2] = "0.05";
  ExpectError(j, "walls[1][2] is not a number");
  j = BaseLayout();
  j["board"]["width"] = "wide";
  ExpectError(j, "board.width is not a number");
  j = BaseLayout();
  j["goal"]["radius"] = nullptr;
  ExpectError(j, "goal.radius is not a number");
  j = BaseLayout();
  j["ball_radius"] = true;
  ExpectError(j, "ball_radius is not a number");
  j = BaseLayout();
  j["holes"][1] = {0.05, 0.05};
  ExpectError(j, "holes[1] needs 3 numbers");
  j = BaseLayout();
  j["holes"][0][2] = json::array();
  ExpectError(j, "holes[0][2] is not a number");
  j = BaseLayout();
  j["walls"][0] = {0.1, 0.0, 0.1, 0.05, 0.0};
  ExpectError(j, "walls[0] needs 4 numbers");
  j = BaseLayout();
  j["start"] = {0.03};
  ExpectError(j, "start needs 2 numbers");
  j = BaseLayout();
  j["goal"]["center"] = "middle";
  ExpectError(j, "goal.center needs 2 numbers");
  j = BaseLayout();
  j["waypoints"][2][1] = "y";
  ExpectError(j, "waypoints[2][1] is not a number");
  j = BaseLayout();
  j["walls"] = json::object();
  ExpectError(j, "walls is not an array");
  j = BaseLayout();
  j["board"] = {0.2, 0.1};
  ExpectError(j, "board is not an object");
  j = BaseLayout();
  j["name"] = 7;
  ExpectError(j, "name is not a string");
  ExpectError(json::array({1, 2}), "the top level is not an object");
}

TEST(LayoutTest, NotJson) {
  for (const char* text : {"", "{", "{\"name\": \"x\",}", "walls: []"}) {
    const StatusOr<Layout> l = ParseLayout(text, "t.json");
    ASSERT_FALSE(l.ok()) << text;
    EXPECT_EQ(l.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(l.status().message().rfind("t.json: not JSON: ", 0), 0u) << l.status().message();
  }
}

TEST(LayoutTest, OverflowingNumberIsRejected) {
  // JSON has no NaN or infinity; a literal too large for a double is the nearest thing, and the
  // parser refuses it rather than reading infinity.
  std::string text = BaseLayout().dump();
  const std::string key = "\"ball_radius\":0.00635";
  ASSERT_NE(text.find(key), std::string::npos);
  text.replace(text.find(key), key.size(), "\"ball_radius\":1e999");
  const StatusOr<Layout> l = ParseLayout(text, "t.json");
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(l.status().message().rfind("t.json: not JSON: ", 0), 0u) << l.status().message();
}

TEST(LayoutTest, SizesMustBePositive) {
  json j = BaseLayout();
  j["board"]["width"] = -0.2;
  ExpectError(j, "board.width must be positive, not -0.2");
  j = BaseLayout();
  j["board"]["height"] = 0;
  ExpectError(j, "board.height must be positive, not 0");
  j = BaseLayout();
  j["ball_radius"] = 0;
  ExpectError(j, "ball_radius must be positive, not 0");
  j = BaseLayout();
  j["wall_radius"] = -0.001;
  ExpectError(j, "wall_radius must not be negative, not -0.001");
  j = BaseLayout();
  j["holes"][1][2] = -0.0075;
  ExpectError(j, "holes[1] radius must be positive, not -0.0075");
  j = BaseLayout();
  j["goal"]["radius"] = 0;
  ExpectError(j, "goal.radius must be positive, not 0");
  j = BaseLayout();
  j["board"]["width"] = 6.0;
  ExpectError(j, "board 6 x 0.1 m is larger than 1 m a side");
}

// Found by fuzz-maze-board-json (tests/fuzz/crashes-fixed/maze-board-json/): a BRIO board
// stretched to 2.3 x 4.2 m, whose reachability grid (2.4 M cells at 2 mm) took 37 s under the
// sanitizers and 1 s in Release for every such board anyone sends. Boards are at most 1 m a side
// now (500 x 500 cells), refused before a grid is built.
TEST(LayoutTest, ABoardLargerThanAMetreASideIsRefusedBeforeItsGridIsBuilt) {
  std::ifstream f(std::string(TRAJLIB_SOURCE_DIR) +
                  "/tests/fuzz/crashes-fixed/maze-board-json/"
                  "timeout-29c2543228cb5ecd34551061557ea32f36f7135c");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(text.empty());
  auto layout = ParseLayout(text, "fuzz.json");
  ASSERT_FALSE(layout.ok());
  EXPECT_EQ(layout.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(layout.status().message().find("board 2.276 x 4.231 m is larger than 1 m a side"),
            std::string::npos)
      << layout.status().ToString();
  // A board at the limit is checked as any other.
  json j = BaseLayout();
  j["board"]["width"] = kMaxBoardSide;
  j["board"]["height"] = kMaxBoardSide;
  EXPECT_TRUE(ParseLayout(j.dump(), "largest.json").ok());
}

TEST(LayoutTest, ZeroWallRadiusIsAllowed) {
  json j = BaseLayout();
  j["wall_radius"] = 0;
  EXPECT_TRUE(Parse(j).ok());
}

TEST(LayoutTest, WallsMustLieOnTheBoard) {
  json j = BaseLayout();
  j["walls"][1] = {0.15, 0.05, 0.25, 0.05};
  ExpectError(j, "walls[1] (0.15, 0.05)-(0.25, 0.05) is off the board");
  j = BaseLayout();
  j["walls"][0] = {0.1, -0.01, 0.1, 0.05};
  ExpectError(j, "walls[0] (0.1, -0.01)-(0.1, 0.05) is off the board");
  // Measured walls that end on an edge may overshoot it by rounding.
  j = BaseLayout();
  j["walls"][1] = {0.15, 0.05, 0.2 + 1e-12, 0.05};
  EXPECT_TRUE(Parse(j).ok());
}

TEST(LayoutTest, StartMustBeOnTheBoard) {
  json j = BaseLayout();
  j["start"] = {0.01, 0.5};
  ExpectError(j, "start (0.01, 0.5) is off the board");
  j["start"] = {-0.03, 0.03};
  ExpectError(j, "start (-0.03, 0.03) is off the board");
}

TEST(LayoutTest, StartMustNotBeInAHole) {
  json j = BaseLayout();
  j["start"] = {0.053, 0.047};  // 4.2 mm from holes[1]'s centre, radius 7.5 mm
  ExpectError(j, "start (0.053, 0.047) is inside holes[1]");
}

TEST(LayoutTest, StartMustNotTouchAWall) {
  // 8 mm from walls[0] (x = 0.1): inside the contact distance 8.85 mm.
  json j = BaseLayout();
  j["start"] = {0.092, 0.03};
  ExpectError(j,
              "start (0.092, 0.03) is 0.008 m from walls[0], within the contact distance "
              "0.00885 m");
  // 9 mm is clear of it (and the goal is still reachable from that side).
  j["start"] = {0.091, 0.03};
  EXPECT_TRUE(Parse(j).ok()) << Parse(j).status().ToString();
  // The board's edges are walls too.
  j["start"] = {0.03, 0.005};
  ExpectError(j,
              "start (0.03, 0.005) is 0.005 m from the bottom board edge, within the contact "
              "distance 0.00635 m");  // edges are faces: ball_radius
  j["start"] = {0.195, 0.03};
  ExpectError(j,
              "start (0.195, 0.03) is 0.005 m from the right board edge, within the contact "
              "distance 0.00635 m");
}

TEST(LayoutTest, GoalMustBeOnTheBoard) {
  json j = BaseLayout();
  j["goal"]["center"] = {0.21, 0.03};
  ExpectError(j, "goal.center (0.21, 0.03) is off the board");
}

TEST(LayoutTest, GoalMustBeReachable) {
  // A wall across the whole board between start and goal.
  json j = BaseLayout();
  j["walls"][0] = {0.1, 0.0, 0.1, 0.1};
  ExpectError(j, "goal is unreachable from the start in configuration space");
  // A gap narrower than the marble is no way through either: 15 mm between wall end and top
  // edge, the marble's centre needs 2 x 8.85 mm.
  j["walls"][0] = {0.1, 0.0, 0.1, 0.085};
  ExpectError(j, "goal is unreachable from the start in configuration space");
  // 20 mm is enough.
  j["walls"][0] = {0.1, 0.0, 0.1, 0.08};
  EXPECT_TRUE(Parse(j).ok()) << Parse(j).status().ToString();
  // A goal zone the marble's centre cannot enter (in the corner, within contact distance of
  // both edges) is unreachable.
  j = BaseLayout();
  j["goal"] = {{"center", {0.199, 0.001}}, {"radius", 0.004}};
  ExpectError(j, "goal is unreachable from the start in configuration space");
  // A hole ring around the start.
  j = BaseLayout();
  for (int k = 0; k < 12; ++k) {
    const double a = k * std::numbers::pi / 6;
    j["holes"].push_back({0.03 + 0.02 * std::cos(a), 0.03 + 0.02 * std::sin(a), 0.0075});
  }
  ExpectError(j, "goal is unreachable from the start in configuration space");
}

TEST(LayoutTest, UnitsMustBeMetres) {
  json j = BaseLayout();
  j["units"] = "mm";
  ExpectError(j, "units must be \"m\", not \"mm\"");
  j["units"] = 1;
  ExpectError(j, "units is not a string");
}

TEST(LayoutTest, ValidateLayoutChecksCodeBuiltLayouts) {
  StatusOr<Layout> l = Parse(BaseLayout());
  ASSERT_TRUE(l.ok());
  EXPECT_TRUE(ValidateLayout(*l, "code").ok());
  Layout bad = *l;
  bad.start.x() = std::nan("");
  EXPECT_EQ(ValidateLayout(bad, "code").message(), "code: start is not finite");
  bad = *l;
  bad.walls[1].b.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ValidateLayout(bad, "code").message(), "code: walls[1] is not finite");
  bad = *l;
  bad.width = std::nan("");
  EXPECT_EQ(ValidateLayout(bad, "code").message(), "code: board.width is not finite");
  bad = *l;
  bad.holes[0].radius = 0;
  EXPECT_EQ(ValidateLayout(bad, "code").code(), StatusCode::kInvalidArgument);
}

TEST(LayoutTest, LoadLayoutReportsUnreadableFiles) {
  const StatusOr<Layout> l = LoadLayout("/nonexistent/maze.json");
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(l.status().message(), "cannot read '/nonexistent/maze.json'");
}

TEST(LayoutTest, LoadLayoutNamesTheFileInErrors) {
  const std::string path = ::testing::TempDir() + "/layout_test_units.json";
  json j = BaseLayout();
  j["units"] = "mm";
  {
    std::ofstream out(path);
    out << j.dump(2);
  }
  const StatusOr<Layout> l = LoadLayout(path);
  ASSERT_FALSE(l.ok());
  EXPECT_EQ(l.status().message(), path + ": units must be \"m\", not \"mm\"");
  std::remove(path.c_str());
}

TEST(LayoutTest, RoundTripsTheBrioBoards) {
  for (const BrioBoard& b : kBrioBoards) {
    SCOPED_TRACE(b.file);
    json file = ReadJsonFile(DataFile(b.file));
    file["wall_radius"] = 0.0005;  // see BrioBoardsAsMeasuredFailOnlyTheReachabilityCheck
    const StatusOr<Layout> l = ParseLayout(file.dump(), b.file);
    ASSERT_TRUE(l.ok()) << l.status().ToString();
    const std::string text = LayoutToJson(*l);
    const StatusOr<Layout> back = ParseLayout(text, "round trip");
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    ExpectSameLayout(*l, *back);
    EXPECT_EQ(LayoutToJson(*back), text);
    // The same values as the file, key by key.
    const json written = json::parse(text);
    for (const char* key : {"name", "description", "units", "board", "ball_radius", "wall_radius",
                            "walls", "holes", "start", "goal", "waypoints"}) {
      EXPECT_EQ(written.at(key), file.at(key)) << key;
    }
  }
}

TEST(LayoutTest, RoundTripIsExactForAwkwardDoubles) {
  StatusOr<Layout> l = Parse(BaseLayout());
  ASSERT_TRUE(l.ok());
  Layout a = *l;
  a.name = "awkward \"quoted\" name\n";
  a.width = 0.1 + 0.1 + 0.0000000000000001 + 0.1 - 0.1;  // not a short decimal
  a.height = 1.0 / 9.0;
  a.ball_radius = std::nextafter(0.00635, 1.0);
  a.walls[1].a.x() = 1.0 / 3.0 * 0.1;
  a.holes[0].center.y() = 0.07 + 1e-17;
  a.start = {std::sqrt(2.0) / 50, 0.03};
  a.goal_radius = std::nextafter(0.008, 0.0);
  a.waypoints.push_back({std::numbers::pi / 100, std::numbers::e / 100});
  ASSERT_TRUE(ValidateLayout(a, "a").ok()) << ValidateLayout(a, "a").ToString();
  const StatusOr<Layout> b = ParseLayout(LayoutToJson(a), "a");
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  ExpectSameLayout(a, *b);
}

}  // namespace
}  // namespace trajlib::maze
