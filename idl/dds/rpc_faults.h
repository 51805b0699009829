// Faults of the request/reply layer that nobody is there to answer: told to a process-wide hook.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

#include "idl/status.h"

namespace trajlib::dds {

/// What went wrong.
enum class RpcFaultKind {
  kReplyWrite,  ///< a reply dds_write refused: its requester never sees it (one per attempt)
  kWorker,      ///< a server's worker thread stopped: the service answers no more requests
  kRoute,       ///< a client's reply route could not be made, or the route thread cannot wait
};

/// Told of a fault on `topic` that no reply can carry, of client `client_id` (0 when the fault
/// is no one client's). Called on the thread that met the fault — a DDS listener (the policy hot
/// path), a server's worker thread, a route thread — under one process-wide mutex, so it must be
/// quick, must not call back into the server and must not call SetRpcFaultHook or
/// ReportRpcFault. Only faults call it: the serving path does not pay for it otherwise.
using RpcFaultHook = std::function<void(RpcFaultKind kind, std::string_view topic,
                                        uint64_t client_id, const Status& fault)>;

/// Sets the hook (empty: nobody is told). A server sets it once, before it serves
/// (trajlib-server logs a warning; reply-write faults at most one line a second).
void SetRpcFaultHook(RpcFaultHook hook);

/// Tells the hook, if one is set. Thread-safe.
void ReportRpcFault(RpcFaultKind kind, std::string_view topic, uint64_t client_id,
                    const Status& fault);

}  // namespace trajlib::dds
