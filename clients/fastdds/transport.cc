#include "clients/fastdds/transport.h"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <memory>
#include <string>

namespace trajlib::fastdds {

StatusOr<Transport> ParseTransport(std::string_view name) {
  if (name == "loopback") return Transport::kLoopback;
  if (name == "default") return Transport::kDefault;
  return Status::InvalidArgument("--transport must be loopback or default, not '" +
                                 std::string(name) + "'");
}

void ApplyTransport(Transport transport, uint32_t domain,
                    eprosima::fastdds::dds::DomainParticipantQos* qos) {
  if (transport == Transport::kDefault) return;
  using eprosima::fastrtps::rtps::IPLocator;
  using eprosima::fastrtps::rtps::Locator_t;
  qos->transport().use_builtin_transports = false;  // no shared memory
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  qos->transport().user_transports.push_back(udp);
  auto& builtin = qos->wire_protocol().builtin;
  // A unicast metatraffic locator given (port 0: Fast DDS's own port for its participant id)
  // keeps Fast DDS from adding its multicast discovery locator.
  Locator_t own;
  IPLocator::setIPv4(own, 127, 0, 0, 1);
  own.port = 0;
  builtin.metatrafficUnicastLocatorList.push_back(own);
  for (uint32_t i = 0; i < kLoopbackIndices; ++i) {
    Locator_t peer;
    IPLocator::setIPv4(peer, 127, 0, 0, 1);
    peer.port = 7410 + 250 * domain + i;
    builtin.initialPeersList.push_back(peer);
  }
}

}  // namespace trajlib::fastdds
