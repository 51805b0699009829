// Tests of the progress line (clients/common/progress.h) and of the plural helper every message
// counts with (idl/plural.h).
#include "clients/common/progress.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "idl/plural.h"

namespace trajlib::client {
namespace {

using std::chrono::milliseconds;

/// Everything written to `f` so far.
std::string Written(std::FILE* f) {
  std::fflush(f);
  const long end = std::ftell(f);
  std::string s(static_cast<size_t>(end), '\0');
  std::rewind(f);
  const size_t n = std::fread(s.data(), 1, s.size(), f);
  s.resize(n);
  std::fseek(f, 0, SEEK_END);
  return s;
}

TEST(PluralTest, OneIsSingularEverythingElsePlural) {
  EXPECT_EQ(Plural(1, "trajectory", "trajectories"), "1 trajectory");
  EXPECT_EQ(Plural(0, "trajectory", "trajectories"), "0 trajectories");
  EXPECT_EQ(Plural(size_t{3}, "trajectory", "trajectories"), "3 trajectories");
  EXPECT_EQ(Plural(1, "plan"), "1 plan");
  EXPECT_EQ(Plural(uint64_t{2}, "plan"), "2 plans");
  EXPECT_EQ(Plural(-1, "board"), "-1 boards");
}

TEST(ProgressTest, NotATerminalNothingIsWrittenButPrintedLines) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress p(f, false);
    EXPECT_FALSE(p.enabled());
    p.Show("start 1/3");
    p.Tick("planning", milliseconds(0));
    std::this_thread::sleep_for(milliseconds(250));
    p.EndTick();
    p.Print(f, "a line of output");
    p.Clear();
  }
  EXPECT_EQ(Written(f), "a line of output\n");
  std::fclose(f);
}

TEST(ProgressTest, ShowsTicksAndClearsInPlace) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress p(f, true, 40);
    p.Show("start 1/3");
    EXPECT_EQ(Written(f), "\rstart 1/3\033[K");
    p.Tick("planning", milliseconds(0));
    std::this_thread::sleep_for(milliseconds(1250));
    p.EndTick();
    const std::string w = Written(f);
    EXPECT_NE(w.find("\rplanning ... 0 s\033[K"), std::string::npos) << w;
    EXPECT_NE(w.find("\rplanning ... 1 s\033[K"), std::string::npos) << w;
    // The tick ended: the standing line again.
    EXPECT_EQ(w.substr(w.rfind('\r')), "\rstart 1/3\033[K") << w;
    // Output goes past the line, which is drawn again below it.
    p.Print(f, "start 0: success");
    EXPECT_EQ(Written(f).substr(w.size()), "\r\033[Kstart 0: success\n\rstart 1/3\033[K");
    // Cut to the width, control characters as spaces.
    p.Show("a\nb " + std::string(60, 'x'));
    const std::string cut = Written(f);
    EXPECT_EQ(cut.substr(cut.rfind('\r')), "\ra b " + std::string(36, 'x') + "\033[K");
    p.Clear();
    EXPECT_EQ(Written(f).substr(cut.size()), "\r\033[K");
  }
  std::fclose(f);
}

TEST(ProgressTest, AShortTickDrawsNothingAndTicksNest) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress p(f, true, 80);
    p.Tick("waiting for a trajlib server");  // 0.3 s before it shows
    std::this_thread::sleep_for(milliseconds(50));
    p.EndTick();
    EXPECT_EQ(Written(f), "");

    p.Tick("sending 3 trajectories", milliseconds(0));
    std::this_thread::sleep_for(milliseconds(150));
    p.Tick("waiting for a trajlib server", milliseconds(300));
    std::this_thread::sleep_for(milliseconds(150));
    // The inner tick is not due yet: the outer one stands.
    std::string w = Written(f);
    EXPECT_EQ(w.substr(w.rfind('\r')), "\rsending 3 trajectories ... 0 s\033[K") << w;
    std::this_thread::sleep_for(milliseconds(350));
    w = Written(f);
    EXPECT_EQ(w.substr(w.rfind('\r')), "\rwaiting for a trajlib server ... 0 s\033[K") << w;
    p.EndTick();
    w = Written(f);
    EXPECT_EQ(w.substr(w.rfind('\r')), "\rsending 3 trajectories ... 0 s\033[K") << w;
    p.EndTick();
    w = Written(f);
    EXPECT_EQ(w.substr(w.rfind('\r')), "\r\033[K") << w;
  }
  std::fclose(f);
}

TEST(ProgressTest, ServerWaitProgressTicksOnlyOnATerminal) {
  Progress off(stderr, false);
  EXPECT_FALSE(ServerWaitProgress(off, 3, std::chrono::seconds(10)));
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    Progress on(f, true, 120);
    const auto told = ServerWaitProgress(on, 3, std::chrono::seconds(10));
    ASSERT_TRUE(told);
    told(true);
    std::this_thread::sleep_for(milliseconds(450));
    told(false);
  }
  const std::string w = Written(f);
  EXPECT_NE(w.find("\rwaiting for a trajlib server on DDS domain 3 (up to 10 s) ... 0 s\033[K"),
            std::string::npos)
      << w;
  EXPECT_EQ(w.substr(w.size() - 4), "\r\033[K") << w;
  std::fclose(f);
}

}  // namespace
}  // namespace trajlib::client
