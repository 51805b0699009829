// DDS Security for trajlib's participants: the security folder, the Cyclone configuration, the
// role partitions.
#include "idl/dds/security.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace trajlib::dds {
namespace {

constexpr std::string_view kRolePrefix = "trajlib.role.";

std::string& Role() {
  static std::string role;
  return role;
}

std::string& Folder() {  // the folder UseSecurity read, absolute
  static std::string folder;
  return folder;
}

// The whole file `path` into *text; false when it cannot be read.
bool ReadFile(const std::filesystem::path& path, std::string* text) {
  std::ifstream f(path);
  if (!f) return false;
  text->assign(std::istreambuf_iterator<char>(f), {});
  return true;
}

bool IsClientRole(std::string_view role) {
  for (std::string_view r : kClientRoles) {
    if (r == role) return true;
  }
  return false;
}

}  // namespace

StatusOr<SecurityFiles> ReadSecurityFolder(const std::string& dir) {
  std::error_code ec;
  const std::filesystem::path folder = std::filesystem::absolute(dir, ec);
  if (ec || !std::filesystem::is_directory(folder, ec)) {
    return Status::NotFound("security folder '" + dir +
                            "' is not a directory (deploy/security/make-certs mints one)");
  }
  SecurityFiles files;
  struct Entry {
    const char* name;
    std::string* path;
  };
  const Entry entries[] = {
      {"identity_ca.pem", &files.identity_ca}, {"cert.pem", &files.certificate},
      {"key.pem", &files.private_key},         {"permissions_ca.pem", &files.permissions_ca},
      {"governance.p7s", &files.governance},   {"permissions.p7s", &files.permissions}};
  std::string text;
  for (const Entry& e : entries) {
    const std::filesystem::path p = (folder / e.name).lexically_normal();
    if (!ReadFile(p, &text) || text.empty()) {
      return Status::NotFound("security folder '" + dir + "' has no readable " + e.name +
                              " (deploy/security/make-certs mints one)");
    }
    *e.path = p.string();
  }
  if (!ReadFile(folder / "role", &text)) {
    return Status::NotFound("security folder '" + dir +
                            "' has no readable role (deploy/security/make-certs mints one)");
  }
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ' || text.back() == '\r')) {
    text.pop_back();
  }
  if (text != kServerRole && !IsClientRole(text)) {
    return Status::InvalidArgument("security folder '" + dir + "': role '" + text +
                                   "' is none of server, robot, operator, admin");
  }
  files.role = text;
  return files;
}

std::string SecurityConfig(const SecurityFiles& files) {
  const auto uri = [](const std::string& path) { return "file:" + path; };
  return "<Security>"
         "<Authentication><Library path=\"dds_security_auth\"/>"
         "<IdentityCA>" +
         uri(files.identity_ca) + "</IdentityCA><IdentityCertificate>" + uri(files.certificate) +
         "</IdentityCertificate><PrivateKey>" + uri(files.private_key) +
         "</PrivateKey></Authentication>"
         "<AccessControl><Library path=\"dds_security_ac\"/><Governance>" +
         uri(files.governance) + "</Governance><PermissionsCA>" + uri(files.permissions_ca) +
         "</PermissionsCA><Permissions>" + uri(files.permissions) +
         "</Permissions></AccessControl>"
         "<Cryptographic><Library path=\"dds_security_crypto\"/></Cryptographic>"
         "</Security>";
}

Status UseSecurity(const std::string& dir, bool server) {
  std::error_code ec;
  const std::string folder = std::filesystem::absolute(dir, ec).lexically_normal().string();
  if (!Role().empty()) {
    if (folder == Folder()) return Status::Ok();
    return Status::FailedPrecondition("DDS Security is on already, with '" + Folder() + "'");
  }
  TRAJLIB_ASSIGN_OR_RETURN(SecurityFiles files, ReadSecurityFolder(dir));
  if (server && files.role != kServerRole) {
    return Status::FailedPrecondition("security folder '" + dir + "' is a " + files.role +
                                      "'s, not the server's");
  }
  if (!server && files.role == kServerRole) {
    return Status::FailedPrecondition("security folder '" + dir +
                                      "' is the server's; a client takes a robot's, an "
                                      "operator's or an admin's");
  }
  const char* before = std::getenv("CYCLONEDDS_URI");
  std::string uri = before != nullptr ? before : "";
  if (!uri.empty()) uri += ",";
  uri += SecurityConfig(files);
  if (setenv("CYCLONEDDS_URI", uri.c_str(), 1) != 0) return Status::Internal("setenv failed");
  Role() = files.role;
  Folder() = folder;
  return Status::Ok();
}

std::string_view SecurityRole() { return Role(); }

std::string RolePartition(std::string_view role) {
  std::string p(kRolePrefix);
  p += role;
  return p;
}

std::vector<std::string> ClientRolePartitions() {
  std::vector<std::string> partitions;
  for (std::string_view r : kClientRoles) partitions.push_back(RolePartition(r));
  return partitions;
}

std::string RequestRole(dds_entity_t reader, dds_instance_handle_t publication) {
  dds_builtintopic_endpoint_t* writer = dds_get_matched_publication_data(reader, publication);
  if (writer == nullptr) return "";
  std::string role;
  uint32_t n = 0;
  char** names = nullptr;
  if (writer->qos != nullptr && dds_qget_partition(writer->qos, &n, &names)) {
    uint32_t roles = 0;
    for (uint32_t i = 0; i < n; ++i) {
      const std::string_view name(names[i]);
      if (name.substr(0, kRolePrefix.size()) == kRolePrefix) {
        ++roles;
        role = name.substr(kRolePrefix.size());
      }
      dds_free(names[i]);
    }
    dds_free(names);
    if (roles != 1) role.clear();  // a writer in two roles' partitions is in none
  }
  dds_builtintopic_free_endpoint(writer);
  return role;
}

}  // namespace trajlib::dds
