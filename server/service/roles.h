// Who may do what on a secured server (deploy/security/README.md): the operations of the
// library and terrain services by the role of the client that sent them.
#pragma once

#include <string_view>

#include "idl/dds/services.h"
#include "idl/status.h"

namespace trajlib::service {

/// Whether a client of `role` ("robot", "operator", "admin"; empty or any other word: none)
/// may send `request`. Every role lists, gets, exports and creates (an empty library, to grow
/// it); operator and admin import without replace and add demonstrations; admin alone deletes
/// and imports with replace. kPermissionDenied naming the role and the op otherwise.
/// Thread-safe, allocates only for a refusal's message.
Status AdmitLibraryRequest(const trajlib_LibraryRequest& request, std::string_view role);

/// As AdmitLibraryRequest for the terrain service: every role lists and gets; operator and
/// admin import without replace; admin alone deletes and imports with replace.
Status AdmitTerrainRequest(const trajlib_TerrainRequest& request, std::string_view role);

}  // namespace trajlib::service
