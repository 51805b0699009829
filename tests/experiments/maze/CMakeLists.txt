# The marble maze experiments: value-function transfer (thesis ch. 2), the comparison of value
# iteration, transfer and trajectory libraries, learning curves (fig 3.4), and the hardware
# stand-in's physics check.

# trajlib_maze_experiments: the ch. 2 experiment protocols (maze pools, transfer experiment,
# comparison and its report). May depend on: trajlib_maze_dp, trajlib_maze_planning,
# trajlib_maze_driver, trajlib_core, trajlib_records, nlohmann_json.
add_library(trajlib_maze_experiments STATIC
  compare_experiment.cc
  compare_experiment.h
  compare_report.cc
  compare_report.h
  maze_pools.cc
  maze_pools.h
  transfer_experiment.cc
  transfer_experiment.h
)
target_link_libraries(trajlib_maze_experiments
  PUBLIC trajlib_maze_dp trajlib_maze_planning trajlib_maze_driver trajlib_core trajlib_records
         nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib_maze_experiments)

# exp-dp-transfer: thesis 2.4 (relative computation against training mazes; figs 2.4-2.7).
add_executable(exp-dp-transfer exp_dp_transfer_main.cc)
target_link_libraries(exp-dp-transfer PRIVATE trajlib_maze_experiments CLI11::CLI11
                                              nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dp-transfer)

# exp-dp-library: one maze solved by value iteration, written as a value-policy library file.
add_executable(exp-dp-library exp_dp_library_main.cc)
target_link_libraries(exp-dp-library PRIVATE trajlib_maze_experiments trajlib_maze_dp CLI11::CLI11
                                             nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dp-library)

# exp-maze-compare: time to a first successful policy and success under noise for value
# iteration, transfer and a trajectory library.
add_executable(exp-maze-compare exp_maze_compare_main.cc)
target_link_libraries(exp-maze-compare PRIVATE trajlib_maze_experiments CLI11::CLI11
                                               nlohmann_json::nlohmann_json)
trajlib_warnings(exp-maze-compare)

# exp-maze-learning: thesis fig 3.4, learning curves of libraries grown through a server.
add_executable(exp-maze-learning exp_maze_learning.cc)
target_link_libraries(exp-maze-learning PRIVATE trajlib_maze_client trajlib_maze_rig trajlib_cli
                                                trajlib_client trajlib_experiment_support
                                                trajlib_dds CLI11::CLI11
                                                nlohmann_json::nlohmann_json)
add_dependencies(exp-maze-learning trajlib-server)
trajlib_warnings(exp-maze-learning)

# exp-maze-sweep: maze planner settings against maze A, maze B and generated random mazes.
add_executable(exp-maze-sweep exp_maze_sweep.cc)
target_link_libraries(exp-maze-sweep PRIVATE trajlib_maze_client trajlib_client
                                             trajlib_experiment_support trajlib_maze_driver
                                             CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(exp-maze-sweep trajlib-server)
trajlib_warnings(exp-maze-sweep)

# maze-rig-check: the hardware stand-in's physics against closed forms (rolling acceleration,
# restitution).
add_executable(maze-rig-check rig_check_main.cc)
target_link_libraries(maze-rig-check PRIVATE trajlib_maze_rig)
trajlib_warnings(maze-rig-check)

if(TRAJLIB_BUILD_TESTS)
  # The transfer experiment on small mazes (seconds, not the hour of the full one).
  trajlib_test(maze_experiment_transfer_tests SOURCES transfer_experiment_test.cc small_mazes.h
               LIBS trajlib_maze_experiments)
  # The comparison: plans with A* and runs many trials, so a target of its own.
  trajlib_test(maze_experiment_compare_tests SOURCES compare_experiment_test.cc small_mazes.h
               LIBS trajlib_maze_experiments)
endif()
