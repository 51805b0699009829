// Tests of Status and StatusOr.
#include "idl/status.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace trajlib {
namespace {

TEST(StatusTest, DefaultIsOk) {
  Status s;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kOk);
  EXPECT_EQ(s.ToString(), "OK");
}

TEST(StatusTest, CarriesCodeAndMessage) {
  Status s = Status::NotFound("library 'x' does not exist");
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(s.IsNotFound());
  EXPECT_EQ(s.ToString(), "NOT_FOUND: library 'x' does not exist");
  EXPECT_EQ(s.WithContext("get").message(), "get: library 'x' does not exist");
  EXPECT_EQ(s.WithContext("get").code(), StatusCode::kNotFound);
}

TEST(StatusTest, WireValuesAreStable) {
  // The numbers are part of the wire contract (trajlib.idl repeats them).
  EXPECT_EQ(static_cast<int>(StatusCode::kInvalidArgument), 1);
  EXPECT_EQ(static_cast<int>(StatusCode::kNotFound), 2);
  EXPECT_EQ(static_cast<int>(StatusCode::kFailedPrecondition), 4);
  EXPECT_EQ(static_cast<int>(StatusCode::kDataLoss), 5);
  EXPECT_EQ(static_cast<int>(StatusCode::kCancelled), 12);
  EXPECT_EQ(static_cast<int>(StatusCode::kPermissionDenied), 13);
  EXPECT_EQ(StatusCodeName(StatusCode::kPermissionDenied), "PERMISSION_DENIED");
  EXPECT_EQ(StatusCodeName(static_cast<StatusCode>(99)), "UNKNOWN");
}

StatusOr<int> Half(int x) {
  if (x % 2 != 0) return Status::InvalidArgument("odd");
  return x / 2;
}

StatusOr<int> Quarter(int x) {
  TRAJLIB_ASSIGN_OR_RETURN(int h, Half(x));
  return Half(h);
}

TEST(StatusOrTest, ValueAndError) {
  EXPECT_EQ(Quarter(8).value(), 2);
  EXPECT_EQ(Quarter(6).status().code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(Quarter(3).ok());
}

TEST(StatusOrTest, OkStatusBecomesInternal) {
  StatusOr<int> s(Status::Ok());
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kInternal);
}

TEST(StatusOrTest, MoveOnlyValue) {
  StatusOr<std::unique_ptr<int>> p(std::make_unique<int>(7));
  ASSERT_TRUE(p.ok());
  std::unique_ptr<int> v = std::move(p).value();
  EXPECT_EQ(*v, 7);
}

TEST(StatusOrDeathTest, ValueOfErrorAborts) {
  StatusOr<int> s(Status::NotFound("gone"));
  EXPECT_DEATH((void)s.value(), "NOT_FOUND: gone");
}

}  // namespace
}  // namespace trajlib
