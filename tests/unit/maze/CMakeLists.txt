# The maze world's layouts, configuration-space grid and random mazes.
trajlib_test(maze_layout_tests
  SOURCES layout_test.cc cspace_grid_test.cc maze_generator_test.cc trace_test.cc
  LIBS trajlib_maze_driver nlohmann_json::nlohmann_json)

# The simulator (thesis 1.2.1) and the A* planner (3.3.1).
trajlib_test(maze_sim_tests SOURCES simulator_test.cc LIBS trajlib_maze_driver)
trajlib_test(maze_planner_tests SOURCES astar_planner_test.cc LIBS trajlib_maze_planning)
trajlib_test(maze_growth_tests SOURCES library_growth_test.cc LIBS trajlib_maze_planning)
trajlib_test(maze_ompl_tests SOURCES ompl_planner_test.cc LIBS trajlib_maze_planning)
# Model update (3.3.2): the simulator corrected by observed transitions.
trajlib_test(maze_model_update_tests SOURCES updated_model_test.cc LIBS trajlib_maze_planning)
