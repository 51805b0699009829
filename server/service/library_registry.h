// The libraries a server holds in memory, looked up by name without a lock on the hot path.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "idl/status.h"
#include "server/core/policy_library.h"

namespace trajlib::service {

/// Name -> loaded library, plus the libraries that failed to load and why.
///
/// Find is lock-free and allocation-free (an atomic load of an immutable map, looked up with a
/// string_view); Put and Erase copy the map under a mutex and publish the copy. A library
/// found by Find stays valid for as long as the caller holds the returned pointer.
class LibraryRegistry {
 public:
  LibraryRegistry();
  LibraryRegistry(const LibraryRegistry&) = delete;
  LibraryRegistry& operator=(const LibraryRegistry&) = delete;

  /// The library of that name, or nullptr.
  std::shared_ptr<core::PolicyLibrary> Find(std::string_view name) const;
  /// Why the library of that name could not be loaded, or ok when it did not fail.
  Status LoadError(std::string_view name) const;

  void Put(std::shared_ptr<core::PolicyLibrary> library);
  void PutLoadError(const std::string& name, Status error);
  void Erase(std::string_view name);

  size_t size() const;
  std::vector<std::shared_ptr<core::PolicyLibrary>> All() const;

 private:
  struct Hash {
    using is_transparent = void;
    size_t operator()(std::string_view s) const { return std::hash<std::string_view>{}(s); }
  };
  using Map =
      std::unordered_map<std::string, std::shared_ptr<core::PolicyLibrary>, Hash, std::equal_to<>>;
  /// Publishes `next`; keeps replaced libraries until no query holds them. Requires mutex_.
  void Publish(std::shared_ptr<const Map> next, std::shared_ptr<core::PolicyLibrary> replaced);

  std::atomic<std::shared_ptr<const Map>> map_;
  // Libraries taken out of the map, kept until no query holds them so that a library is never
  // destroyed inside a policy query (guarded by mutex_).
  std::vector<std::shared_ptr<core::PolicyLibrary>> retired_;
  std::vector<std::shared_ptr<const Map>> retired_maps_;
  std::map<std::string, Status, std::less<>> load_errors_;  // guarded by mutex_
  mutable std::mutex mutex_;
};

}  // namespace trajlib::service
