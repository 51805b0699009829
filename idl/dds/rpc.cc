// Shared pieces of the request/reply layer.
#include <mutex>
#include <random>
#include <utility>

#include "idl/dds/rpc_client.h"
#include "idl/dds/rpc_faults.h"

namespace trajlib::dds {
namespace {

std::mutex fault_hook_mutex;
RpcFaultHook fault_hook;  // guarded by fault_hook_mutex

}  // namespace

void SetRpcFaultHook(RpcFaultHook hook) {
  std::lock_guard<std::mutex> lock(fault_hook_mutex);
  fault_hook = std::move(hook);
}

void ReportRpcFault(RpcFaultKind kind, std::string_view topic, uint64_t client_id,
                    const Status& fault) {
  std::lock_guard<std::mutex> lock(fault_hook_mutex);
  if (fault_hook) fault_hook(kind, topic, client_id, fault);
}

uint64_t RandomClientId() {
  std::random_device rd;
  std::mt19937_64 gen((static_cast<uint64_t>(rd()) << 32) ^ rd());
  uint64_t id = 0;
  while (id == 0) id = gen();
  return id;
}

}  // namespace trajlib::dds
