# trajlib_maze_dp: value-function policies for the marble maze and their transfer between mazes
# through local features (thesis ch. 2), solved policies as value-policy libraries, and the
# comparison with trajectory libraries (issue 4). May depend on: trajlib_maze_driver,
# trajlib_records, trajlib_core (the metric; the nearest-neighbour policy of the comparison),
# trajlib_maze_planning (A* and library growth, for the comparison: the same server layer; OMPL's
# headers stay out, ompl_planner.h is not included), Eigen, nanoflann, nlohmann_json (the
# comparison's report). No DDS, no SQLite.
add_library(trajlib_maze_dp STATIC
  compare_experiment.cc
  compare_experiment.h
  compare_report.cc
  compare_report.h
  dp_library.cc
  dp_library.h
  local_features.cc
  local_features.h
  maze_mdp.cc
  maze_mdp.h
  maze_pools.cc
  maze_pools.h
  policy_classifier.cc
  policy_classifier.h
  policy_iteration.cc
  policy_iteration.h
  transfer.cc
  transfer.h
  transfer_experiment.cc
  transfer_experiment.h
  trial.cc
  trial.h
  value_grid.cc
  value_grid.h
  value_iteration.cc
  value_iteration.h
)
target_link_libraries(trajlib_maze_dp PUBLIC trajlib_maze_driver trajlib_maze_planning
                                             trajlib_records trajlib_core Eigen3::Eigen
                                             nanoflann::nanoflann nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib_maze_dp)

# exp-dp-transfer: the experiments of thesis 2.4 (relative computation against training mazes).
add_executable(exp-dp-transfer exp_dp_transfer_main.cc)
target_link_libraries(exp-dp-transfer PRIVATE trajlib_maze_dp CLI11::CLI11
                                              nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dp-transfer)

# exp-dp-library: one maze solved by value iteration, written as a value-policy library file.
add_executable(exp-dp-library exp_dp_library_main.cc)
target_link_libraries(exp-dp-library PRIVATE trajlib_maze_dp CLI11::CLI11
                                             nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dp-library)

# exp-maze-compare: the thesis's central comparison (issue 4): time to a first successful policy
# and success under noise for value iteration, transfer and a trajectory library.
add_executable(exp-maze-compare exp_maze_compare_main.cc)
target_link_libraries(exp-maze-compare PRIVATE trajlib_maze_dp CLI11::CLI11
                                               nlohmann_json::nlohmann_json)
trajlib_warnings(exp-maze-compare)
