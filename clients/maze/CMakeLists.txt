# trajlib_maze_client (the trial loop, callable from tests and experiments) and the
# `trajlib-maze` client.
# May depend on: trajlib_client, trajlib_maze_driver, trajlib_maze_rig (the hardware stand-in),
# trajlib_dds (UseConfigFile), CLI11, nlohmann_json.
add_library(trajlib_maze_client STATIC
  maze_run.cc
  maze_run.h
)
target_link_libraries(trajlib_maze_client PUBLIC trajlib_client trajlib_maze_driver)
trajlib_warnings(trajlib_maze_client)

add_executable(trajlib-maze trajlib_maze_main.cc)
target_link_libraries(trajlib-maze PRIVATE trajlib_maze_client trajlib_client trajlib_maze_driver
                                           trajlib_maze_rig trajlib_dds CLI11::CLI11
                                           nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib-maze)

