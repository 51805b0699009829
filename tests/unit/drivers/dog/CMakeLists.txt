# drivers/dog: the LittleDog model, kinematics, heightmaps, stance geometry, safety monitor, body
# pose, flight path, step and terrain records, terrain generators, demonstration recordings
# (CSV, checks, segmentation, records).
trajlib_test(dog_model_tests
  SOURCES model_test.cc kinematics_test.cc heightmap_test.cc stance_test.cc safety_monitor_test.cc
          body_pose_test.cc flight_path_test.cc step_record_test.cc terrain_record_test.cc
          recording_csv_test.cc segmentation_test.cc behaviour_record_test.cc
  LIBS trajlib_dog nlohmann_json::nlohmann_json)
trajlib_test(dog_terrain_tests SOURCES terrain_generators_test.cc terrain_modify_test.cc
  LIBS trajlib_dog)
