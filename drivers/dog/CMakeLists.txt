# trajlib_dog: the LittleDog model and kinematics, stance geometry, the safety monitor and body
# pose of thesis 3.4.1 / A.2, heightmaps, terrain generators and point-cloud import/export
# (thesis 1.2.2, appendix A.1). May depend on: trajlib_records (Status),
# Eigen; PCL privately, and only in point_cloud_io.cc. No DDS, no SQLite, no MuJoCo.
add_library(trajlib_dog STATIC
  body_pose.cc
  body_pose.h
  heightmap.cc
  heightmap.h
  kinematics.cc
  kinematics.h
  model.h
  point_cloud_io.cc
  point_cloud_io.h
  safety_monitor.cc
  safety_monitor.h
  stance.cc
  stance.h
  terrain_generators.cc
  terrain_generators.h
)
target_link_libraries(trajlib_dog
  PUBLIC trajlib_records Eigen3::Eigen
  PRIVATE pcl_common pcl_io pcl_filters pcl_kdtree)
target_include_directories(trajlib_dog SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(trajlib_dog PRIVATE ${PCL_DEFINITIONS})
trajlib_warnings(trajlib_dog)
