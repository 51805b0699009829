// Tests of the figs 2.4-2.7 pictures (clients/cli/transfer_plot.h) and of `trajlib render
// --transfer-results`, run as the built program (no server).
#include "clients/cli/transfer_plot.h"

#include <cairo.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "clients/cli/picture.h"
#include "tests/support/png_pixels.h"
#include "tests/support/server_process.h"

namespace trajlib::cli {
namespace {

using trajlib::testing::RunProgram;
using trajlib::testing::TempDir;

constexpr const char* kTwoSequences = R"({
  "relative_computation": {"1": 0.3, "2": 0.2, "10": 0.1},
  "relative_computation_by_sequence": {"1": {"1": 0.4, "2": 0.25, "10": 0.1},
                                       "2": {"1": 0.2, "2": 0.15, "10": 0.1}},
  "description": "goal", "actions": 25, "full_update_fraction": 0.01})";

TEST(TransferPlotTest, ReadsSequencesAndTheirMean) {
  auto curves = TransferCurvesFromJson(kTwoSequences, "a.json", /*per_sequence=*/true);
  ASSERT_TRUE(curves.ok()) << curves.status().ToString();
  ASSERT_EQ(curves->size(), 3u);
  EXPECT_EQ((*curves)[0].label, "training sequence 1");
  EXPECT_DOUBLE_EQ((*curves)[0].relative.at(2), 0.25);
  EXPECT_EQ((*curves)[2].label, "mean of the sequences");
  // Keys are numbers of mazes, in numeric order (10 after 2).
  EXPECT_EQ((*curves)[2].relative.rbegin()->first, 10);
  EXPECT_DOUBLE_EQ((*curves)[2].relative.at(10), 0.1);
}

TEST(TransferPlotTest, MeanOnlyIsLabelledBySettingsOrByTheCaller) {
  auto curves = TransferCurvesFromJson(kTwoSequences, "a.json", /*per_sequence=*/false);
  ASSERT_TRUE(curves.ok());
  ASSERT_EQ(curves->size(), 1u);
  EXPECT_EQ((*curves)[0].label, "goal-aligned, 25 actions, 1 % full updates");
  auto named = TransferCurvesFromJson(kTwoSequences, "a.json", false, "mine");
  ASSERT_TRUE(named.ok());
  EXPECT_EQ((*named)[0].label, "mine");
}

TEST(TransferPlotTest, RefusesWhatIsNotAResult) {
  for (const char* bad :
       {"not json", "{}", R"({"relative_computation": []})", R"({"relative_computation": {}})",
        R"({"relative_computation": {"one": 0.2}})", R"({"relative_computation": {"0": 0.2}})",
        R"({"relative_computation": {"1": "x"}})", R"({"relative_computation": {"1": -0.5}})",
        // The plot's grid is every 0.2: 1e9 would be 5e9 lines.
        R"({"relative_computation": {"1": 1e9}})"}) {
    auto c = TransferCurvesFromJson(bad, "bad.json", true);
    ASSERT_FALSE(c.ok()) << bad;
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(c.status().message().find("bad.json"), std::string::npos) << c.status().message();
  }
}

// The settings the label is made of, of the wrong kind: refused naming the field (the first was
// found while writing fuzz-json-files: `trajlib render --transfer-results` ended in an uncaught
// exception).
TEST(TransferPlotTest, RefusesSettingsOfTheWrongKindWhenTheyMakeTheLabel) {
  const std::string curve = R"("relative_computation": {"1": 0.3})";
  for (const auto& [setting, field] : std::vector<std::pair<std::string, std::string>>{
           {R"("description": 5)", "description"},
           {R"("actions": "nine")", "actions"},
           {R"("actions": 0)", "actions"},
           {R"("actions": 1e3)", "actions"},
           {R"("full_update_fraction": "0.5")", "full_update_fraction"},
           {R"("full_update_fraction": 2)", "full_update_fraction"}}) {
    const std::string doc = "{" + curve + ", " + setting + "}";
    auto c = TransferCurvesFromJson(doc, "bad.json", false);
    ASSERT_FALSE(c.ok()) << doc;
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument) << doc;
    EXPECT_NE(c.status().message().find("bad.json': " + field), std::string::npos)
        << c.status().message();
    // A label of the caller's needs none of them.
    EXPECT_TRUE(TransferCurvesFromJson(doc, "bad.json", false, "mine").ok()) << doc;
  }
}

// Cairo stops drawing at the first string that is not UTF-8: a title from a Latin-1 file name
// left a picture with axes only. Such bytes are drawn as '?'.
TEST(TransferPlotTest, ATitleThatIsNotUtf8IsDrawnWithQuestionMarks) {
  EXPECT_EQ(PictureText("gel\xe4nde \xff"), "gel?nde ?");
  EXPECT_EQ(PictureText("Gel\xc3\xa4nde \xe2\x86\x92 \xf0\x9f\x90\x95"),
            "Gel\xc3\xa4nde \xe2\x86\x92 \xf0\x9f\x90\x95");  // ä, an arrow, a dog
  EXPECT_EQ(PictureText("\xc0\xaf \xed\xa0\x80 \xf4\x90\x80\x80 \xe2\x86"),
            "?? ??? ???? ??");  // overlong, a surrogate, past U+10FFFF, cut short
  TempDir dir;
  auto curves = TransferCurvesFromJson(kTwoSequences, "a.json", true);
  ASSERT_TRUE(curves.ok());
  const std::string bad = dir.path() + "/bad.png", asked = dir.path() + "/asked.png";
  ASSERT_TRUE(RenderTransferCurves(*curves, "bad \xff title", bad).ok());
  ASSERT_TRUE(RenderTransferCurves(*curves, "bad ? title", asked).ok());
  std::ifstream a(bad, std::ios::binary), b(asked, std::ios::binary);
  const std::string pa((std::istreambuf_iterator<char>(a)), {});
  const std::string pb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_GT(pa.size(), 5000u);
  EXPECT_EQ(pa, pb);
  // Drawing that fails anyway is an error, and leaves no file.
  for (const char* name : {"/raw.png", "/raw.svg"}) {
    const std::string raw = dir.path() + name;
    const Status st = WritePicture(raw, 100, 100, [](cairo_t* cr) {
      cairo_move_to(cr, 10, 10);
      cairo_show_text(cr, "\xff");
    });
    EXPECT_EQ(st.code(), StatusCode::kInternal) << st.ToString();
    EXPECT_NE(st.message().find("cannot draw '" + raw + "'"), std::string::npos) << st.ToString();
    EXPECT_FALSE(std::filesystem::exists(raw)) << raw;
  }
}

TEST(TransferPlotTest, DrawsPngAndSvgAndRefusesNothingToDraw) {
  TempDir dir;
  auto curves = TransferCurvesFromJson(kTwoSequences, "a.json", true);
  ASSERT_TRUE(curves.ok());
  const std::string png = dir.path() + "/f.png", svg = dir.path() + "/f.svg";
  ASSERT_TRUE(RenderTransferCurves(*curves, "t", png).ok());
  ASSERT_TRUE(RenderTransferCurves(*curves, "t", svg).ok());
  EXPECT_GT(std::filesystem::file_size(png), 5000u);
  EXPECT_GT(std::filesystem::file_size(svg), 1000u);
  EXPECT_EQ(RenderTransferCurves({}, "t", png).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(RenderTransferCurves(*curves, "t", dir.path() + "/f.jpg").code(),
            StatusCode::kInvalidArgument);
}

TEST(TransferPlotTest, LegendIsBelowThePlot) {
  TempDir dir;
  auto curves = TransferCurvesFromJson(kTwoSequences, "a.json", true);
  ASSERT_TRUE(curves.ok());
  const std::string png = dir.path() + "/f.png";
  ASSERT_TRUE(RenderTransferCurves(*curves, "t", png).ok());
  const trajlib::testing::PngPixels pic = trajlib::testing::ReadPng(png);
  // The plot ends at 404 px and its axis label at about 446: below them the legend, with the
  // first curve's red and the second's blue swatch.
  auto red = [](const auto& c) { return c[0] > 150 && c[1] < 90 && c[2] < 90; };
  auto blue = [](const auto& c) { return c[2] > 150 && c[0] < 80; };
  ASSERT_GT(pic.height, 470);
  EXPECT_GT(pic.Count(0, 452, pic.width, pic.height, red), 0);
  EXPECT_GT(pic.Count(0, 452, pic.width, pic.height, blue), 0);
  EXPECT_GT(pic.Count(0, 452, pic.width, pic.height, trajlib::testing::Inked), 800);
  // Inside the plot's upper right, where the curves may run, no legend text (no black).
  auto black = [](const auto& c) { return c[0] < 60 && c[1] < 60 && c[2] < 60; };
  EXPECT_EQ(pic.Count(300, 70, 690, 200, black), 0);
}

TEST(TransferPlotTest, CommandDrawsFilesWithLabelsAndNamesABadFile) {
  TempDir dir;
  const std::string a = dir.path() + "/a.json", bad = dir.path() + "/bad.json";
  std::ofstream(a) << kTwoSequences;
  std::ofstream(bad) << "{\"relative_computation\": {\"1\": \"x\"}}";
  const std::string png = dir.path() + "/fig.png";
  auto run = RunProgram(dir.path(), "trajlib",
                        "render --transfer-results " + a + " " + a +
                            " --label one --label two -o " + png + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("\"label\":\"two\""), std::string::npos) << run.out;
  EXPECT_TRUE(std::filesystem::exists(png));
  auto wrong = RunProgram(dir.path(), "trajlib",
                          "render --transfer-results " + bad + " -o " + dir.path() + "/x.png");
  EXPECT_NE(wrong.code, 0);
  EXPECT_NE(wrong.err.find("bad.json"), std::string::npos) << wrong.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() + "/x.png"));
  auto labels = RunProgram(dir.path(), "trajlib",
                           "render --transfer-results " + a + " --label x --label y -o " + png);
  EXPECT_NE(labels.code, 0);
  EXPECT_NE(labels.err.find("one --label per"), std::string::npos) << labels.err;
}

}  // namespace
}  // namespace trajlib::cli
