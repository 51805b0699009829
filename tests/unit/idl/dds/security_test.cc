// DDS Security's folder and configuration (no participant is created: the folder checks and
// the configuration text only).
#include "idl/dds/security.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace trajlib::dds {
namespace {

class SecurityFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "trajlib-sec-XXXXXX").string();
    dir_ = mkdtemp(tmpl.data());
    for (const char* f : {"identity_ca.pem", "cert.pem", "key.pem", "permissions_ca.pem",
                          "governance.p7s", "permissions.p7s"}) {
      std::ofstream(dir_ + "/" + f) << "x";
    }
    std::ofstream(dir_ + "/role") << "robot\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(SecurityFolderTest, ReadsEveryFileAsAnAbsolutePath) {
  auto files = ReadSecurityFolder(dir_);
  ASSERT_TRUE(files.ok()) << files.status().ToString();
  EXPECT_EQ(files->role, "robot");
  EXPECT_EQ(files->certificate, dir_ + "/cert.pem");
  const std::string xml = SecurityConfig(*files);
  EXPECT_NE(xml.find("<IdentityCertificate>file:" + dir_ + "/cert.pem</IdentityCertificate>"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<Permissions>file:" + dir_ + "/permissions.p7s</Permissions>"),
            std::string::npos);
  EXPECT_NE(xml.find("<Library path=\"dds_security_crypto\"/>"), std::string::npos);
}

TEST_F(SecurityFolderTest, AMissingFileIsNamed) {
  std::filesystem::remove(dir_ + "/governance.p7s");
  auto files = ReadSecurityFolder(dir_);
  EXPECT_EQ(files.status().code(), StatusCode::kNotFound);
  EXPECT_NE(files.status().message().find("governance.p7s"), std::string::npos)
      << files.status().ToString();
  EXPECT_EQ(ReadSecurityFolder(dir_ + "/none").status().code(), StatusCode::kNotFound);
}

TEST_F(SecurityFolderTest, AnUnknownRoleIsRefused) {
  std::ofstream(dir_ + "/role") << "root\n";
  EXPECT_EQ(ReadSecurityFolder(dir_).status().code(), StatusCode::kInvalidArgument);
}

TEST(SecurityRolesTest, RolePartitions) {
  EXPECT_EQ(RolePartition("robot"), "trajlib.role.robot");
  EXPECT_EQ(ClientRolePartitions(),
            (std::vector<std::string>{"trajlib.role.robot", "trajlib.role.operator",
                                      "trajlib.role.admin"}));
}

}  // namespace
}  // namespace trajlib::dds
