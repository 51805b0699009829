// Trial traces: the JSON round trip and the errors for malformed files.
#include "drivers/maze/trace.h"

#include <gtest/gtest.h>

namespace trajlib::maze {
namespace {

TrialTrace Sample() {
  TrialTrace t;
  // Strings by construction: GCC 12's -Wrestrict misfires on assigning literals to strings.
  t.maze = std::string("brio-8-holes");
  t.library = std::string("a");
  t.index = 7;
  t.end = std::string("hole");
  t.steps.push_back({{0.14, 0.22, 0.0, 0.0}, {-0.007, 0.0035}, (3ull << 32) | 5, 0.25});
  t.steps.push_back({{0.139, 0.22, -0.03, 0.001}, {-0.007, 0.0}, (3ull << 32) | 6, 0.125});
  t.hole = 4;
  t.period_s = 1.0 / 30;
  t.stalls = {1};
  return t;
}

TEST(TraceTest, RoundTripKeepsEveryField) {
  const TrialTrace t = Sample();
  auto parsed = ParseTraces(TracesToJson({t, t}), "test");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  ASSERT_EQ(parsed->size(), 2u);
  const TrialTrace& p = (*parsed)[1];
  EXPECT_EQ(p.maze, t.maze);
  EXPECT_EQ(p.library, t.library);
  EXPECT_EQ(p.index, t.index);
  EXPECT_EQ(p.end, t.end);
  ASSERT_EQ(p.steps.size(), t.steps.size());
  for (size_t i = 0; i < t.steps.size(); ++i) {
    EXPECT_EQ(p.steps[i].state, t.steps[i].state);
    EXPECT_EQ(p.steps[i].action, t.steps[i].action);
    EXPECT_EQ(p.steps[i].segment, t.steps[i].segment);
    EXPECT_DOUBLE_EQ(p.steps[i].distance, t.steps[i].distance);
  }
  EXPECT_EQ(p.hole, 4);
  EXPECT_EQ(p.period_s, t.period_s);
  EXPECT_EQ(p.stalls, t.stalls);
}

TEST(TraceTest, TracesWithoutHolePeriodOrStallsStillParse) {
  // Written before the hole, the period and the stalls were recorded.
  const char* old = R"({"traces": [{"maze": "m", "library": "l", "end": "hole", "index": 2,
      "steps": [{"s": [0.1, 0.2, 0, 0], "a": [0, 0], "segment": 1, "d": 0}]}]})";
  auto parsed = ParseTraces(old, "old.json");
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  ASSERT_EQ(parsed->size(), 1u);
  EXPECT_EQ((*parsed)[0].hole, -1);
  EXPECT_EQ((*parsed)[0].period_s, 0);
  EXPECT_TRUE((*parsed)[0].stalls.empty());
  // A trial that fell in no hole writes no hole and no period it does not know.
  TrialTrace t = Sample();
  t.hole = -1;
  t.period_s = 0;
  const std::string text = TracesToJson({t});
  EXPECT_EQ(text.find("\"hole\":"), std::string::npos) << text;
  EXPECT_EQ(text.find("\"period\":"), std::string::npos) << text;
}

TEST(TraceTest, MalformedDocumentsNameTheField) {
  struct Case {
    const char* json;
    const char* field;
  };
  const Case cases[] = {
      {"not json", "the document"},
      {"{}", "traces"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "steps": []}]})",
       "traces[0].index"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "index": 0,
           "steps": [{"s": [1, 2, 3], "a": [0, 0], "segment": 1, "d": 0}]}]})",
       "traces[0].steps[0].s"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "index": 0,
           "steps": [{"s": [1, 2, 3, 4], "a": [0, "x"], "segment": 1, "d": 0}]}]})",
       "traces[0].steps[0].a[1]"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "index": 0,
           "steps": [{"s": [1, 2, 3, 4], "a": [0, 0], "segment": -1, "d": 0}]}]})",
       "traces[0].steps[0].segment"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "index": 0, "hole": "x",
           "steps": []}]})",
       "traces[0].hole"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "index": 0, "period": 0,
           "steps": []}]})",
       "traces[0].period"},
      {R"({"traces": [{"maze": "m", "library": "l", "end": "goal", "index": 0, "stalls": [1],
           "steps": [{"s": [1, 2, 3, 4], "a": [0, 0], "segment": 1, "d": 0}]}]})",
       "traces[0].stalls[0]"},
  };
  for (const Case& c : cases) {
    auto parsed = ParseTraces(c.json, "f.json");
    ASSERT_FALSE(parsed.ok()) << c.json;
    EXPECT_TRUE(parsed.status().IsInvalidArgument());
    EXPECT_NE(parsed.status().message().find(c.field), std::string::npos)
        << parsed.status().message();
    EXPECT_NE(parsed.status().message().find("f.json"), std::string::npos);
  }
}

TEST(TraceTest, MissingFileIsNotFound) {
  auto r = ReadTraceFile("/nonexistent/trace.json");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(r.status().IsNotFound());
}

}  // namespace
}  // namespace trajlib::maze
