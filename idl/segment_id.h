// Segment ids: how a stored state/action pair is named on the wire (PolicyReply.segment,
// FeedbackRequest.segments). Part of the wire contract: the server, the store and the clients
// all read them this way.
#pragma once

#include <cstdint>

namespace trajlib {

/// A segment id packs the id of its trajectory (upper 32 bits) and its position within that
/// trajectory (lower 32 bits), so feedback on a segment needs no lookup table to find its row.
constexpr uint64_t SegmentId(uint64_t trajectory, uint32_t index) {
  return (trajectory << 32) | index;
}
constexpr uint64_t SegmentTrajectory(uint64_t segment) { return segment >> 32; }
constexpr uint32_t SegmentIndex(uint64_t segment) {
  return static_cast<uint32_t>(segment & 0xffffffffu);
}

/// Trajectory ids must fit the upper half of a segment id.
inline constexpr uint64_t kMaxTrajectoryId = 0xffffffffu;

}  // namespace trajlib
