// Tests of the registry of loaded libraries.
#include "server/service/library_registry.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "server/core/metric.h"

namespace trajlib::service {
namespace {

std::shared_ptr<core::PolicyLibrary> MakeLibrary(const std::string& name) {
  records::LibraryFile file;
  file.mutable_library()->set_name(name);
  file.mutable_library()->set_robot(records::ROBOT_MAZE);
  file.mutable_library()->set_state_dim(4);
  file.mutable_library()->set_action_dim(2);
  *file.mutable_library()->mutable_metric() = core::DefaultMetric(records::ROBOT_MAZE);
  return std::shared_ptr<core::PolicyLibrary>(core::PolicyLibrary::Build(file).value());
}

TEST(LibraryRegistryTest, PutFindErase) {
  LibraryRegistry r;
  EXPECT_EQ(r.Find("a"), nullptr);
  r.Put(MakeLibrary("a"));
  r.Put(MakeLibrary("b"));
  ASSERT_NE(r.Find("a"), nullptr);
  EXPECT_EQ(r.Find("a")->name(), "a");
  EXPECT_EQ(r.size(), 2u);
  EXPECT_EQ(r.All().size(), 2u);
  r.Erase("a");
  EXPECT_EQ(r.Find("a"), nullptr);
  EXPECT_NE(r.Find("b"), nullptr);
  r.Erase("never-there");
  EXPECT_EQ(r.size(), 1u);
}

TEST(LibraryRegistryTest, LoadErrorsAreRememberedUntilTheLibraryLoads) {
  LibraryRegistry r;
  EXPECT_TRUE(r.LoadError("x").ok());
  r.PutLoadError("x", Status::DataLoss("checksum mismatch"));
  EXPECT_EQ(r.LoadError("x").code(), StatusCode::kDataLoss);
  EXPECT_EQ(r.Find("x"), nullptr);
  r.Put(MakeLibrary("x"));
  EXPECT_TRUE(r.LoadError("x").ok());
}

TEST(LibraryRegistryTest, FindWhileReplacing) {
  LibraryRegistry r;
  r.Put(MakeLibrary("hot"));
  std::atomic<bool> done{false};
  std::atomic<int> missing{0};
  std::thread reader([&] {
    while (!done) {
      if (r.Find("hot") == nullptr) ++missing;
    }
  });
  for (int i = 0; i < 200; ++i) {
    r.Put(MakeLibrary("hot"));
    r.Put(MakeLibrary("other" + std::to_string(i)));
  }
  done = true;
  reader.join();
  EXPECT_EQ(missing.load(), 0);  // a replaced library is never briefly absent
}

}  // namespace
}  // namespace trajlib::service
