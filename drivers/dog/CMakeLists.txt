# trajlib_dog: the LittleDog model and kinematics, stance geometry, the safety monitor and body
# pose of thesis 3.4.1 / A.2, heightmaps, terrain generators, step and terrain records (what
# the store keeps), demonstration recordings (CSV, checks, segmentation into steps, records),
# point-cloud import/export (thesis 1.2.2, appendix A.1) and the run traces of `trajlib-dog
# run`. May depend on: trajlib_records (Status, records.proto), Eigen; PCL privately, and only
# in point_cloud_io.cc; nlohmann_json privately (run_trace.cc). No DDS, no SQLite, no MuJoCo.
add_library(trajlib_dog STATIC
  behaviour_record.cc
  behaviour_record.h
  body_pose.cc
  body_pose.h
  flight_path.cc
  flight_path.h
  heightmap.cc
  heightmap.h
  kinematics.cc
  kinematics.h
  model.h
  recording.h
  recording_check.cc
  recording_check.h
  recording_csv.cc
  recording_csv.h
  safety_monitor.cc
  safety_monitor.h
  segmentation.cc
  segmentation.h
  stance.cc
  stance.h
  step_record.cc
  step_record.h
  terrain_record.cc
  terrain_record.h
  terrain_generators.cc
  terrain_generators.h
  terrain_modify.cc
  terrain_modify.h
)
target_link_libraries(trajlib_dog PUBLIC trajlib_records Eigen3::Eigen)
trajlib_warnings(trajlib_dog)
