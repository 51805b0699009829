# drivers/maze: layouts, configuration-space grid, random mazes, traces and the simulator (1.2.1).
trajlib_test(maze_layout_tests
  SOURCES layout_test.cc cspace_grid_test.cc maze_generator_test.cc trace_test.cc
  LIBS trajlib_maze_driver nlohmann_json::nlohmann_json)
trajlib_test(maze_sim_tests SOURCES simulator_test.cc LIBS trajlib_maze_driver)
