// Turning Cyclone DDS return codes into trajlib Status values that name the failing call.
#pragma once

#include <dds/dds.h>

#include <string_view>

#include "idl/status.h"

namespace trajlib::dds {

/// Ok for rc >= 0; otherwise a Status naming `call` and dds_strretcode(rc), e.g.
/// "UNAVAILABLE: dds_create_participant: Error". Timeouts map to kDeadlineExceeded, bad
/// parameters to kInvalidArgument, out-of-resources to kResourceExhausted.
Status FromDds(dds_return_t rc, std::string_view call);

}  // namespace trajlib::dds
