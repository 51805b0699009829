// Who may do what on a secured server: the library and terrain operations by role.
#include "server/service/roles.h"

#include <string>

namespace trajlib::service {
namespace {

// Who may send an operation: every client role, operator and admin, or admin alone.
enum class Needs { kAnyRole, kOperator, kAdmin };

Status Admit(Needs needs, std::string_view role, std::string_view what) {
  const bool admin = role == "admin";
  const bool op = admin || role == "operator";
  const bool any = op || role == "robot";
  const bool ok = needs == Needs::kAnyRole ? any : needs == Needs::kOperator ? op : admin;
  if (ok) return Status::Ok();
  const std::string who = role.empty() ? std::string("a client without a role")
                                       : "a client of role '" + std::string(role) + "'";
  const char* whom = needs == Needs::kAdmin      ? "admin only"
                     : needs == Needs::kOperator ? "operator or admin"
                                                 : "robot, operator or admin";
  return Status::PermissionDenied(who + " may not " + std::string(what) + " (" + whom + ")");
}

}  // namespace

Status AdmitLibraryRequest(const trajlib_LibraryRequest& r, std::string_view role) {
  switch (r.op) {
    case trajlib_LibraryDelete:
      return Admit(Needs::kAdmin, role, "delete a library");
    case trajlib_LibraryImport:
      return r.replace ? Admit(Needs::kAdmin, role, "replace a library")
                       : Admit(Needs::kOperator, role, "import a library");
    case trajlib_LibraryAddDemonstration:
      return Admit(Needs::kOperator, role, "add a demonstration");
    default:  // create, list, get, export, trajectories; unknown ops are the handler's to refuse
      return Admit(Needs::kAnyRole, role, "use the library service");
  }
}

Status AdmitTerrainRequest(const trajlib_TerrainRequest& r, std::string_view role) {
  switch (r.op) {
    case trajlib_TerrainDelete:
      return Admit(Needs::kAdmin, role, "delete a terrain");
    case trajlib_TerrainImport:
      return r.replace ? Admit(Needs::kAdmin, role, "replace a terrain")
                       : Admit(Needs::kOperator, role, "import a terrain");
    default:  // list, get
      return Admit(Needs::kAnyRole, role, "use the terrain service");
  }
}

}  // namespace trajlib::service
