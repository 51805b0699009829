// The store service (trajlib/store): a consistent backup of the server's store, and a check of
// every stored record.
#pragma once

#include "idl/dds/services.h"
#include "server/service/dispatch.h"
#include "server/service/libraries.h"

namespace trajlib::service {

/// Answers StoreBackup (storage::Store::Backup: a copy of one committed version, written on the
/// server's host) and StoreVerify (storage::Store::Verify). Neither takes the mutation lock:
/// the store reads on a connection of its own, so mutations, policy queries and every other
/// service go on while a backup runs.
///
/// Thread-safety: Handle may run concurrently with every other handler.
class StoreHandler {
 public:
  using Service = dds::StoreService;
  static constexpr Dispatch kDispatch = Dispatch::kWorker;

  /// `libraries` must outlive this handler.
  explicit StoreHandler(LibraryState* libraries) : libraries_(libraries) {}
  StoreHandler(const StoreHandler&) = delete;
  StoreHandler& operator=(const StoreHandler&) = delete;

  void Handle(const trajlib_StoreRequest& req, trajlib_StoreReply* rep);

 private:
  Status Run(const trajlib_StoreRequest& req, trajlib_StoreReply* rep);

  LibraryState* libraries_;
};

}  // namespace trajlib::service
