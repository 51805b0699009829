// Creating a DDS domain participant for trajlib's servers and clients.
#pragma once

#include <cstdint>
#include <string>

#include "idl/dds/entity.h"
#include "idl/status.h"

namespace trajlib::dds {

/// Creates a participant on DDS domain `domain`. The Cyclone configuration comes from the
/// CYCLONEDDS_URI environment variable (see UseConfigFile) or Cyclone's defaults.
StatusOr<Entity> CreateParticipant(uint32_t domain);

/// Makes later participants of this process use the Cyclone XML configuration in `path`
/// (sets CYCLONEDDS_URI). Fails with kNotFound when the file is not readable. Call before the
/// first participant is created.
Status UseConfigFile(const std::string& path);

}  // namespace trajlib::dds
