// Creating a DDS domain participant for trajlib's servers and clients.
#include "idl/dds/participant.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "idl/dds/security.h"

namespace trajlib::dds {

StatusOr<Entity> CreateParticipant(uint32_t domain) {
  if (domain > 230) {
    // DDSI port mapping leaves room for domain ids 0..232; keep a margin for participant indices.
    return Status::InvalidArgument("DDS domain id " + std::to_string(domain) +
                                   " is out of range 0..230");
  }
  StatusOr<Entity> participant =
      MakeEntity(dds_create_participant(domain, nullptr, nullptr), "dds_create_participant");
  if (!participant.ok() && !SecurityRole().empty()) {
    return participant.status().WithContext("DDS Security refused this participant's " +
                                            std::string(SecurityRole()) +
                                            " credentials (Cyclone DDS logs why on stderr)");
  }
  return participant;
}

Status UseConfigFile(const std::string& path) {
  std::ifstream f(path);
  if (!f) return Status::NotFound("Cyclone DDS config '" + path + "' is not readable");
  const std::string uri = "file://" + std::filesystem::absolute(path).string();
  if (setenv("CYCLONEDDS_URI", uri.c_str(), 1) != 0) return Status::Internal("setenv failed");
  return Status::Ok();
}

}  // namespace trajlib::dds
