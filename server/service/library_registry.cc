// The libraries a server holds in memory.
#include "server/service/library_registry.h"

namespace trajlib::service {

LibraryRegistry::LibraryRegistry() { map_.store(std::make_shared<const Map>()); }

std::shared_ptr<core::PolicyLibrary> LibraryRegistry::Find(std::string_view name) const {
  const std::shared_ptr<const Map> map = map_.load(std::memory_order_acquire);
  auto it = map->find(name);
  return it == map->end() ? nullptr : it->second;
}

Status LibraryRegistry::LoadError(std::string_view name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = load_errors_.find(name);
  return it == load_errors_.end() ? Status::Ok() : it->second;
}

void LibraryRegistry::Put(std::shared_ptr<core::PolicyLibrary> library) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto next = std::make_shared<Map>(*map_.load());
  load_errors_.erase(library->name());
  (*next)[library->name()] = std::move(library);
  map_.store(std::move(next), std::memory_order_release);
}

void LibraryRegistry::PutLoadError(const std::string& name, Status error) {
  std::lock_guard<std::mutex> lock(mutex_);
  load_errors_[name] = std::move(error);
}

void LibraryRegistry::Erase(std::string_view name) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto next = std::make_shared<Map>(*map_.load());
  auto it = next->find(name);
  if (it != next->end()) next->erase(it);
  auto e = load_errors_.find(name);
  if (e != load_errors_.end()) load_errors_.erase(e);
  map_.store(std::move(next), std::memory_order_release);
}

size_t LibraryRegistry::size() const { return map_.load()->size(); }

std::vector<std::shared_ptr<core::PolicyLibrary>> LibraryRegistry::All() const {
  const std::shared_ptr<const Map> map = map_.load();
  std::vector<std::shared_ptr<core::PolicyLibrary>> out;
  for (const auto& [name, lib] : *map) out.push_back(lib);
  return out;
}

}  // namespace trajlib::service
