// Shared pieces of the request/reply layer.
#include <random>

#include "idl/dds/rpc_client.h"

namespace trajlib::dds {

uint64_t RandomClientId() {
  std::random_device rd;
  std::mt19937_64 gen((static_cast<uint64_t>(rd()) << 32) ^ rd());
  uint64_t id = 0;
  while (id == 0) id = gen();
  return id;
}

}  // namespace trajlib::dds
