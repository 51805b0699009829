// The one place where trajlib decides its DDS quality of service.
#pragma once

#include <dds/dds.h>

#include <memory>

namespace trajlib::dds {

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

/// QoS of every request and reply topic, reader and writer (the wire contract, idl/README.md:
/// reliable, volatile, keep-last). Depth: how many samples per instance (per client) a reader
/// keeps; a client has at most one call in flight, so a small depth loses nothing while
/// bounding memory.
/// Reliability's max_blocking_time bounds how long a write may block on a full peer.
QosPtr RequestReplyQos();

/// QoS of the trajlib/servers topic, its writer and its readers (idl/README.md): reliable,
/// transient-local (a reader that joins later receives each running server's announcement at
/// discovery), keep-last 1 per instance (a server's latest announcement is all that matters).
/// A writer disposes its instance when it is deleted (DDS's default, written out).
QosPtr AnnounceQos();

/// Depth of the keep-last history on request/reply readers and writers.
inline constexpr int32_t kHistoryDepth = 8;

}  // namespace trajlib::dds
