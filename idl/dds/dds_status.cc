// Turning Cyclone DDS return codes into trajlib Status values.
#include "idl/dds/dds_status.h"

#include <string>

namespace trajlib::dds {

Status FromDds(dds_return_t rc, std::string_view call) {
  if (rc >= 0) return Status::Ok();
  std::string message(call);
  message += ": ";
  message += dds_strretcode(rc);
  switch (rc) {
    case DDS_RETCODE_TIMEOUT:
      return Status::DeadlineExceeded(std::move(message));
    case DDS_RETCODE_BAD_PARAMETER:
      return Status::InvalidArgument(std::move(message));
    case DDS_RETCODE_OUT_OF_RESOURCES:
      return Status::ResourceExhausted(std::move(message));
    case DDS_RETCODE_UNSUPPORTED:
      return Status::Unimplemented(std::move(message));
    case DDS_RETCODE_NOT_ALLOWED_BY_SECURITY:  // this participant's permissions do not grant it
      return Status::PermissionDenied(std::move(message));
    case DDS_RETCODE_PRECONDITION_NOT_MET:
    case DDS_RETCODE_NOT_ENABLED:
    case DDS_RETCODE_ILLEGAL_OPERATION:
      return Status::FailedPrecondition(std::move(message));
    default:
      return Status::Unavailable(std::move(message));
  }
}

}  // namespace trajlib::dds
