// RAII ownership of Cyclone DDS entities.
#include "idl/dds/entity.h"

#include "idl/dds/dds_status.h"

namespace trajlib::dds {

void Entity::Reset() {
  if (handle_ > 0) {
    // A failed delete leaves nothing for us to do: the handle is gone either way.
    (void)dds_delete(handle_);
  }
  handle_ = 0;
}

StatusOr<Entity> MakeEntity(dds_entity_t rc, std::string_view call) {
  if (rc < 0) return FromDds(rc, call);
  return Entity(rc);
}

}  // namespace trajlib::dds
