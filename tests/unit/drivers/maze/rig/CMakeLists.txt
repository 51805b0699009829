# The marble maze's hardware stand-in (drivers/maze/rig): force-to-tilt, camera, MJCF, the rig.
trajlib_test(maze_rig_tests
  SOURCES tilt_test.cc camera_test.cc rig_model_test.cc maze_rig_test.cc
  LIBS trajlib_maze_rig)
