// DDS Security for trajlib's participants: the folder deploy/security/make-certs mints for one
// participant, the Cyclone <Security> configuration made from it, and the role partitions that
// tell the server who sent a request (idl/README.md, "Secured deployment").
#pragma once

#include <dds/dds.h>

#include <string>
#include <string_view>
#include <vector>

#include "idl/status.h"

namespace trajlib::dds {

/// The roles of a secured deployment: the server and three kinds of client.
inline constexpr std::string_view kServerRole = "server";
inline constexpr std::string_view kClientRoles[] = {"robot", "operator", "admin"};

/// One participant's security folder (deploy/security/make-certs DIR/ROLE), absolute paths.
struct SecurityFiles {
  std::string identity_ca;     ///< identity_ca.pem: the identity CA's certificate
  std::string certificate;     ///< cert.pem: this participant's, signed by the identity CA
  std::string private_key;     ///< key.pem: its private key
  std::string permissions_ca;  ///< permissions_ca.pem: the permissions CA's certificate
  std::string governance;      ///< governance.p7s: the domain's rules, signed by that CA
  std::string permissions;     ///< permissions.p7s: this participant's grants, signed by it
  std::string role;            ///< the one word in the folder's `role` file
};

/// Reads the folder `dir`. kNotFound naming the first file that is missing or unreadable (and
/// the folder when it is none); kInvalidArgument when `role` names no role above.
StatusOr<SecurityFiles> ReadSecurityFolder(const std::string& dir);

/// The Cyclone <Security> section for `files` (its plugins by the names Debian's Cyclone finds
/// them by, every file as an absolute file: URI): an XML fragment for CYCLONEDDS_URI.
std::string SecurityConfig(const SecurityFiles& files);

/// Turns DDS Security on for the participants this process creates from now on: reads `dir`
/// (ReadSecurityFolder), appends its SecurityConfig to CYCLONEDDS_URI (after the profile
/// UseConfigFile set, if any) and remembers the role (SecurityRole). `server`: the folder must
/// be the server's; otherwise a client role's. kFailedPrecondition for a folder of the other
/// kind, kFailedPrecondition when called again with another folder (again with the same: ok). Call
/// before the first participant is created; not thread-safe (it sets the environment).
Status UseSecurity(const std::string& dir, bool server);

/// The role UseSecurity turned on; empty while security is off.
std::string_view SecurityRole();

/// The partition a client of `role` sends its requests in on the services whose operations
/// belong to different roles (the library and terrain services, S::kByRole):
/// "trajlib.role.<role>". Its permissions let it write there and nowhere else, so the server
/// can tell its role by the partition (RequestRole).
std::string RolePartition(std::string_view role);

/// The role partitions of every client role, where a secured server's readers of those
/// services listen.
std::vector<std::string> ClientRolePartitions();

/// The role of the writer `publication` of a sample `reader` took: the role of its
/// RolePartition, empty when it has none, more than one or is no longer matched. Allocates (reads
/// the writer's discovery data).
std::string RequestRole(dds_entity_t reader, dds_instance_handle_t publication);

}  // namespace trajlib::dds
