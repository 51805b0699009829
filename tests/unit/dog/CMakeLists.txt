# The LittleDog model, kinematics, heightmaps, stance geometry, safety monitor, body pose, flight
# path, step and terrain records, run traces (drivers/dog).
trajlib_test(dog_model_tests
  SOURCES model_test.cc kinematics_test.cc heightmap_test.cc stance_test.cc safety_monitor_test.cc
          body_pose_test.cc flight_path_test.cc step_record_test.cc terrain_record_test.cc run_trace_test.cc
  LIBS trajlib_dog nlohmann_json::nlohmann_json)

# The terrain generators (flat, rocks, slopes, gap, barrier).
trajlib_test(dog_terrain_tests SOURCES terrain_generators_test.cc LIBS trajlib_dog)

# Point-cloud import (PCD, PLY) and export (PCD).
trajlib_test(dog_point_cloud_tests SOURCES point_cloud_io_test.cc LIBS trajlib_dog)

# `trajlib terrain generate` (clients/cli/terrain_command.cc), run as the built program.
trajlib_test(dog_terrain_command_tests SOURCES terrain_command_test.cc LIBS trajlib_dog)
add_dependencies(dog_terrain_command_tests trajlib)
