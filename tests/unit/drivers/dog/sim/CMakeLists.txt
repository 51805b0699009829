# The MuJoCo LittleDog world: MJCF model and hfield mapping, the world (standing, determinism,
# disturbances), appendix A geometry and step execution, the crawl gait, the appendix E bumpers,
# a short walk, and the scripted joystick.
trajlib_test(dog_sim_model_tests SOURCES mjcf_model_test.cc LIBS trajlib_dog_sim mujoco::mujoco)
trajlib_test(dog_sim_world_tests SOURCES dog_world_test.cc LIBS trajlib_dog_sim)
trajlib_test(dog_sim_step_tests
  SOURCES step_geometry_test.cc step_execution_test.cc crawl_gait_test.cc
          virtual_bumpers_test.cc
  LIBS trajlib_dog_sim)
trajlib_test(dog_sim_walk_tests SOURCES walk_run_test.cc LIBS trajlib_dog_sim)
# The scripted joystick: script parsing and refusals, each command's targets (no simulator), and
# a short demonstration in MuJoCo; footsteps files.
trajlib_test(dog_sim_demo_tests
  SOURCES demo_script_test.cc demo_player_test.cc demo_run_test.cc behaviour_playback_test.cc
          footsteps_file_test.cc
  LIBS trajlib_dog_sim)
