// Faults of the request/reply layer that nobody is there to answer: told to a process-wide hook.
#pragma once

#include <cstdint>
#include <functional>
#include <string_view>

#include "idl/status.h"

namespace trajlib::dds {

/// Told of a fault on `topic` that no reply can carry: a reply that could not be written (to
/// client `client_id`; its requester never sees it), a serving thread that stopped, a reply route
/// that could not be made (`client_id` 0 when the fault is no one client's). Called on the thread
/// that met the fault — a DDS listener, a server's worker thread, a route thread — so it must be
/// quick and must not call back into the server. Only faults call it: the serving path does not
/// pay for it otherwise.
using RpcFaultHook =
    std::function<void(std::string_view topic, uint64_t client_id, const Status& fault)>;

/// Sets the hook (empty: nobody is told). A server sets it once, before it serves
/// (trajlib-server logs a warning, at most a few a second).
void SetRpcFaultHook(RpcFaultHook hook);

/// Tells the hook, if one is set. Thread-safe.
void ReportRpcFault(std::string_view topic, uint64_t client_id, const Status& fault);

}  // namespace trajlib::dds
