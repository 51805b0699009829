# trajlib_maze_dp: value-function policies for the marble maze and their transfer between mazes
# through local features (thesis ch. 2), and solved policies as value-policy libraries.
# May depend on: trajlib_maze_driver, trajlib_records, trajlib_core (the library metric), Eigen,
# nanoflann. No DDS, no SQLite. (The experiments of ch. 2 are in tests/experiments/maze.)
add_library(trajlib_maze_dp STATIC
  dp_library.cc
  dp_library.h
  local_features.cc
  local_features.h
  maze_mdp.cc
  maze_mdp.h
  policy_classifier.cc
  policy_classifier.h
  policy_iteration.cc
  policy_iteration.h
  transfer.cc
  transfer.h
  trial.cc
  trial.h
  value_grid.cc
  value_grid.h
  value_iteration.cc
  value_iteration.h
)
target_link_libraries(trajlib_maze_dp PUBLIC trajlib_maze_driver trajlib_records trajlib_core
                                             Eigen3::Eigen
                                      PRIVATE nanoflann::nanoflann)
trajlib_warnings(trajlib_maze_dp)

