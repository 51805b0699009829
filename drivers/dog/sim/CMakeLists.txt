# trajlib_dog_sim: the MuJoCo LittleDog world (MJCF model, servos, motion capture, contacts,
# disturbances), step execution and its controllers (thesis 1.2.2, appendices A–E), and the
# scripted joystick that records demonstrations (thesis 4.3).
# May depend on: trajlib_dog, trajlib_records (Status), Eigen; MuJoCo, FCL and nlohmann_json
# (demonstration scripts, footsteps files) privately (only in .cc files). No DDS, no SQLite.
add_library(trajlib_dog_sim STATIC
  behaviour_playback.cc
  behaviour_playback.h
  body_controller.cc
  body_controller.h
  crawl_gait.cc
  crawl_gait.h
  demo_course.cc
  demo_course.h
  demo_player.cc
  demo_player.h
  demo_script.cc
  demo_script.h
  dog_world.cc
  dog_world.h
  footsteps_file.cc
  footsteps_file.h
  mjcf_model.cc
  mjcf_model.h
  step_execution.cc
  step_execution.h
  step_geometry.cc
  step_geometry.h
  virtual_bumpers.cc
  virtual_bumpers.h
  walk_run.cc
  walk_run.h
)
target_link_libraries(trajlib_dog_sim
  PUBLIC trajlib_dog trajlib_records Eigen3::Eigen
  PRIVATE mujoco::mujoco fcl nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib_dog_sim)
