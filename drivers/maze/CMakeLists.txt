# trajlib_maze_driver: marble maze layouts, configuration space, random mazes, the simulator
# (thesis 1.2.1) and the MazeDriver interface. May depend on: trajlib_records (Status), Eigen,
# nlohmann_json. No DDS, no SQLite.
add_library(trajlib_maze_driver STATIC
  cspace_grid.cc
  cspace_grid.h
  layout.cc
  layout.h
  maze_generator.cc
  maze_generator.h
  simulator.cc
  simulator.h
  trace.cc
  trace.h
)
target_link_libraries(trajlib_maze_driver
  PUBLIC trajlib_records Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib_maze_driver)
