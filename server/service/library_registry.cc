// The libraries a server holds in memory.
#include "server/service/library_registry.h"

#include <utility>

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
  std::shared_ptr<core::PolicyLibrary>& slot = (*next)[library->name()];
  std::shared_ptr<core::PolicyLibrary> replaced = std::exchange(slot, std::move(library));
  Publish(std::move(next), std::move(replaced));
}

void LibraryRegistry::Publish(std::shared_ptr<const Map> next,
                              std::shared_ptr<core::PolicyLibrary> replaced) {
  retired_maps_.push_back(map_.exchange(std::move(next), std::memory_order_acq_rel));
  if (replaced != nullptr) retired_.push_back(std::move(replaced));
  std::erase_if(retired_maps_, [](const auto& map) { return map.use_count() == 1; });
  std::erase_if(retired_, [](const auto& lib) { return lib.use_count() == 1; });
}

void LibraryRegistry::PutLoadError(const std::string& name, Status error) {
  std::lock_guard<std::mutex> lock(mutex_);
  load_errors_[name] = std::move(error);
}

void LibraryRegistry::Erase(std::string_view name) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto next = std::make_shared<Map>(*map_.load());
  std::shared_ptr<core::PolicyLibrary> removed;
  auto it = next->find(name);
  if (it != next->end()) {
    removed = std::move(it->second);
    next->erase(it);
  }
  auto e = load_errors_.find(name);
  if (e != load_errors_.end()) load_errors_.erase(e);
  Publish(std::move(next), std::move(removed));
}

size_t LibraryRegistry::size() const { return map_.load()->size(); }

std::vector<std::shared_ptr<core::PolicyLibrary>> LibraryRegistry::All() const {
  const std::shared_ptr<const Map> map = map_.load();
  std::vector<std::shared_ptr<core::PolicyLibrary>> out;
  for (const auto& [name, lib] : *map) out.push_back(lib);
  return out;
}

}  // namespace trajlib::service
