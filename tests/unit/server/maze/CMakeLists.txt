# server/maze: the A* planner (3.3.1), library growth, OMPL's planners and model update (3.3.2).
trajlib_test(maze_planner_tests SOURCES astar_planner_test.cc LIBS trajlib_maze_planning)
trajlib_test(maze_growth_tests SOURCES library_growth_test.cc LIBS trajlib_maze_planning)
trajlib_test(maze_ompl_tests SOURCES ompl_planner_test.cc LIBS trajlib_maze_planning)
trajlib_test(maze_model_update_tests SOURCES updated_model_test.cc LIBS trajlib_maze_planning)
trajlib_test(maze_planner_preset_tests SOURCES planner_presets_test.cc LIBS trajlib_maze_planning)
