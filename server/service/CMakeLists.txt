# trajlib_service: DDS handlers (wire <-> core <-> storage), one per service, and the
# trajlib-server executable.
# May depend on: trajlib_dds, trajlib_storage, trajlib_core, trajlib_maze_planning,
# trajlib_dog_planning, trajlib_dog_transfer, spdlog, cpp-httplib (metrics_http.cc only).
add_library(trajlib_service STATIC
  answers.cc
  answers.h
  batch_workers.cc
  batch_workers.h
  demo_handler.cc
  demo_handler.h
  dispatch.h
  feedback_handler.cc
  feedback_handler.h
  footstep_handler.cc
  footstep_handler.h
  grow_handler.cc
  grow_handler.h
  libraries.cc
  libraries.h
  library_handler.cc
  library_handler.h
  library_registry.cc
  library_registry.h
  lru_cache.h
  metrics.cc
  metrics.h
  metrics_http.cc
  metrics_http.h
  metrics_text.cc
  metrics_text.h
  policy_handler.cc
  policy_handler.h
  roles.cc
  roles.h
  server.cc
  server.h
  services.cc
  services.h
  status_handler.cc
  status_handler.h
  store_handler.cc
  store_handler.h
  terrain_handler.cc
  terrain_handler.h
  trajectories_handler.cc
  trajectories_handler.h
  transfer_batch.cc
  transfer_batch.h
  transfer_control_handler.cc
  transfer_control_handler.h
  transfer_handler.cc
  transfer_handler.h
  transfer_jobs.cc
  transfer_jobs.h
  transfer_ops.cc
  transfer_ops.h
)
target_link_libraries(trajlib_service
  PUBLIC trajlib_dds trajlib_storage trajlib_core trajlib_maze_planning trajlib_dog_planning
         trajlib_dog_transfer
  PRIVATE spdlog::spdlog PkgConfig::HTTPLIB)
trajlib_warnings(trajlib_service)

add_executable(trajlib-server server_main.cc)
target_link_libraries(trajlib-server PRIVATE trajlib_service CLI11::CLI11 spdlog::spdlog)
trajlib_warnings(trajlib-server)
