// Who may do what on a secured server: every library and terrain op for every role.
#include "server/service/roles.h"

#include <gtest/gtest.h>

#include <string>

namespace trajlib::service {
namespace {

trajlib_LibraryRequest LibraryOp(int32_t op, bool replace = false) {
  trajlib_LibraryRequest r{};
  r.op = op;
  r.replace = replace;
  return r;
}

trajlib_TerrainRequest TerrainOp(int32_t op, bool replace = false) {
  trajlib_TerrainRequest r{};
  r.op = op;
  r.replace = replace;
  return r;
}

// "robot operator admin" as three letters: y (admitted) or n (kPermissionDenied).
template <typename Request, typename Admit>
std::string Verdicts(const Request& r, Admit admit) {
  std::string v;
  for (const char* role : {"robot", "operator", "admin"}) {
    const Status s = admit(r, role);
    EXPECT_TRUE(s.ok() || s.code() == StatusCode::kPermissionDenied) << s.ToString();
    v += s.ok() ? 'y' : 'n';
  }
  return v;
}

TEST(RolesTest, LibraryOpsByRole) {
  const auto v = [](const trajlib_LibraryRequest& r) { return Verdicts(r, AdmitLibraryRequest); };
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryList)), "yyy");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryGet)), "yyy");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryExport)), "yyy");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryTrajectories)), "yyy");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryCreate)), "yyy");  // an empty library, to grow it
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryImport)), "nyy");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryAddDemonstration)), "nyy");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryImport, /*replace=*/true)), "nny");
  EXPECT_EQ(v(LibraryOp(trajlib_LibraryDelete)), "nny");
}

TEST(RolesTest, TerrainOpsByRole) {
  const auto v = [](const trajlib_TerrainRequest& r) { return Verdicts(r, AdmitTerrainRequest); };
  EXPECT_EQ(v(TerrainOp(trajlib_TerrainList)), "yyy");
  EXPECT_EQ(v(TerrainOp(trajlib_TerrainGet)), "yyy");
  EXPECT_EQ(v(TerrainOp(trajlib_TerrainImport)), "nyy");
  EXPECT_EQ(v(TerrainOp(trajlib_TerrainImport, /*replace=*/true)), "nny");
  EXPECT_EQ(v(TerrainOp(trajlib_TerrainDelete)), "nny");
}

TEST(RolesTest, NoRoleOrAnUnknownOneMayDoNothing) {
  for (const char* role : {"", "server", "Admin", "robots"}) {
    const Status s = AdmitLibraryRequest(LibraryOp(trajlib_LibraryList), role);
    EXPECT_EQ(s.code(), StatusCode::kPermissionDenied) << role;
    EXPECT_EQ(AdmitTerrainRequest(TerrainOp(trajlib_TerrainGet), role).code(),
              StatusCode::kPermissionDenied)
        << role;
  }
  const Status s = AdmitLibraryRequest(LibraryOp(trajlib_LibraryDelete), "operator");
  EXPECT_EQ(s.ToString(),
            "PERMISSION_DENIED: a client of role 'operator' may not delete a library (admin only)");
}

}  // namespace
}  // namespace trajlib::service
