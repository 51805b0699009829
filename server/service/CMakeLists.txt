# trajlib_service: DDS handlers (wire <-> core <-> storage) and the trajlib-server executable.
# May depend on: trajlib_dds, trajlib_storage, trajlib_core, trajlib_maze_planning,
# trajlib_dog_planning, spdlog.
add_library(trajlib_service STATIC
  answers.cc
  answers.h
  dog_handlers.cc
  handlers.cc
  handlers.h
  library_registry.cc
  library_registry.h
  lru_cache.h
  server.cc
  server.h
)
target_link_libraries(trajlib_service
  PUBLIC trajlib_dds trajlib_storage trajlib_core trajlib_maze_planning trajlib_dog_planning
  PRIVATE spdlog::spdlog)
trajlib_warnings(trajlib_service)

add_executable(trajlib-server server_main.cc)
target_link_libraries(trajlib-server PRIVATE trajlib_service CLI11::CLI11 spdlog::spdlog)
trajlib_warnings(trajlib-server)
