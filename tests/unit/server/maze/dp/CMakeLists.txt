# server/maze/dp: dynamic programming, local features, the classifier, policy iteration, trials
# and value-policy libraries (thesis ch. 2).
trajlib_test(maze_dp_tests
  SOURCES dp_library_test.cc local_features_test.cc maze_mdp_test.cc policy_classifier_test.cc
          policy_iteration_test.cc transfer_test.cc trial_test.cc value_grid_test.cc
          value_iteration_test.cc test_mazes.h
  LIBS trajlib_maze_dp trajlib_core trajlib_storage)
