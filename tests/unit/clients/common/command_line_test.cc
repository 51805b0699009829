// Tests of the programs' common command-line parsing (clients/common/command_line.h): --help
// reads as a man page.
#include "clients/common/command_line.h"

#include <gtest/gtest.h>

#include <string>

namespace trajlib::client {
namespace {

// The --help text of `app` parsed as program `program` started by the path argv[0].
std::string Help(CLI::App& app, const char* program, std::optional<int>* exit) {
  char path[] = "/some/build/bin/started-as";
  char help[] = "--help";
  char* argv[] = {path, help};
  ::testing::internal::CaptureStdout();
  *exit = ParseCommandLine(app, 2, argv, program);
  return ::testing::internal::GetCapturedStdout();
}

// The usage line names the program, not the path it was started by, and the help ends with the
// environment, the files and where to read on.
TEST(CommandLineTest, HelpNamesTheProgramAndEndsWithEnvironmentFilesSeeAlso) {
  CLI::App app{"prog: does one thing."};
  std::optional<int> exit;
  const std::string text = Help(app, "prog", &exit);
  ASSERT_TRUE(exit.has_value());
  EXPECT_EQ(*exit, 0);
  EXPECT_NE(text.find("Usage: prog [OPTIONS]"), std::string::npos) << text;
  EXPECT_EQ(text.find("/some/build/bin"), std::string::npos) << text;
  const size_t environment = text.find("ENVIRONMENT\n");
  const size_t files = text.find("FILES\n");
  const size_t see_also = text.find("SEE ALSO\n");
  ASSERT_NE(environment, std::string::npos) << text;
  ASSERT_NE(files, std::string::npos) << text;
  ASSERT_NE(see_also, std::string::npos) << text;
  EXPECT_LT(text.find("Options:"), environment);
  EXPECT_LT(environment, files);
  EXPECT_LT(files, see_also);
  EXPECT_NE(text.find("CYCLONEDDS_URI"), std::string::npos);
  EXPECT_NE(text.find("/etc/trajlib/loopback.xml"), std::string::npos);
}

// A program's own footer is kept.
TEST(CommandLineTest, AnOwnFooterIsKept) {
  CLI::App app{"prog: does one thing."};
  app.footer("OWN FOOTER");
  std::optional<int> exit;
  const std::string text = Help(app, "prog", &exit);
  EXPECT_NE(text.find("OWN FOOTER"), std::string::npos) << text;
  EXPECT_EQ(text.find("ENVIRONMENT\n"), std::string::npos) << text;
}

}  // namespace
}  // namespace trajlib::client
