// How the Fast DDS client reaches a trajlib server: the transport and discovery settings that
// match the server's Cyclone DDS profile.
#pragma once

#include <cstdint>
#include <string_view>

#include "idl/status.h"

namespace eprosima::fastdds::dds {
class DomainParticipantQos;
}

namespace trajlib::fastdds {

enum class Transport {
  /// For a server on deploy/cyclonedds-loopback.xml: UDPv4 on 127.0.0.1 only (Fast DDS's
  /// shared-memory transport off: Cyclone speaks UDP only), no multicast (the loopback profile
  /// has none), and the discovery announcements sent by unicast to every port a Cyclone
  /// process on that profile may listen on: 7410 + 250 * domain + i for the participant
  /// indices i in 0..kLoopbackIndices-1 (the profile's port mapping: ParticipantGain 1,
  /// UnicastMetaOffset 10, MaxAutoParticipantIndex 149).
  kLoopback,
  /// Fast DDS's own defaults (or its XML profile, FASTRTPS_DEFAULT_PROFILES_FILE): multicast
  /// discovery on 239.255.0.1:7400 + 250 * domain, which finds a server on the LAN profile
  /// (deploy/cyclonedds-lan.xml).
  kDefault,
};

/// Cyclone participant indices the loopback profile allows (its MaxAutoParticipantIndex + 1).
inline constexpr uint32_t kLoopbackIndices = 150;

/// "loopback" or "default"; kInvalidArgument for any other name.
StatusOr<Transport> ParseTransport(std::string_view name);

/// Sets `qos`'s transports and initial peers for `transport` on DDS domain `domain` (0..232).
void ApplyTransport(Transport transport, uint32_t domain,
                    eprosima::fastdds::dds::DomainParticipantQos* qos);

}  // namespace trajlib::fastdds
