# trajlib_maze_rig: the marble maze's hardware stand-in (thesis 1.2.1, 3.3.2) — a MuJoCo board
# tilted by two speed-limited servos, a rolling marble and a 30 Hz camera with noise and latency,
# behind maze::MazeDriver. May depend on: trajlib_maze_driver, Eigen; MuJoCo privately (only in
# the .cc files). No DDS, no SQLite.
add_library(trajlib_maze_rig STATIC
  camera.cc
  camera.h
  maze_rig.cc
  maze_rig.h
  rig_model.cc
  rig_model.h
  tilt.cc
  tilt.h
)
target_link_libraries(trajlib_maze_rig
  PUBLIC trajlib_maze_driver Eigen3::Eigen
  PRIVATE mujoco::mujoco)
trajlib_warnings(trajlib_maze_rig)

