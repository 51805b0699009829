// Protobuf records carried as the bytes of a DDS octet sequence (trajlib.idl's payload fields).
#pragma once

#include <google/protobuf/message_lite.h>

#include <cstdint>
#include <string>

#include "idl/dds/entity.h"
#include "idl/status.h"

namespace trajlib::dds {

/// The bound of every payload sequence in trajlib.idl.
inline constexpr size_t kMaxPayloadBytes = 67108864;

/// Serialises `msg` into `*seq`. kResourceExhausted when it exceeds the wire's 64 MiB bound.
template <typename Seq>
Status SetPayload(const google::protobuf::MessageLite& msg, Seq* seq) {
  std::string bytes;
  if (!msg.SerializeToString(&bytes)) return Status::Internal("serialising a record failed");
  if (bytes.size() > kMaxPayloadBytes) {
    return Status::ResourceExhausted("the message would be " + std::to_string(bytes.size()) +
                                     " bytes; the wire carries at most 64 MiB");
  }
  AssignSequence(*seq, reinterpret_cast<const uint8_t*>(bytes.data()),
                 static_cast<uint32_t>(bytes.size()));
  return Status::Ok();
}

/// Parses `*msg` from `seq`; false when the bytes are not a valid message of that type.
template <typename Seq>
bool ParsePayload(const Seq& seq, google::protobuf::MessageLite* msg) {
  return msg->ParseFromArray(seq._buffer, static_cast<int>(seq._length));
}

}  // namespace trajlib::dds
