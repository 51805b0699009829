# trajlib_dog_io: terrain point clouds (PCD/PLY import, PCD export; thesis 1.2.2, appendix A.1)
# and the JSON run traces of `trajlib-dog run`. Used by the command line, the dog client and the
# experiments; the server never links it (it receives heightmaps, not point clouds).
# May depend on: trajlib_dog, trajlib_records; PCL and nlohmann_json privately (only in the .cc
# files). No DDS, no SQLite, no MuJoCo.
add_library(trajlib_dog_io STATIC
  point_cloud_headers.cc
  point_cloud_headers.h
  point_cloud_io.cc
  point_cloud_io.h
  run_trace.cc
  run_trace.h
)
target_link_libraries(trajlib_dog_io
  PUBLIC trajlib_dog trajlib_records
  PRIVATE pcl_common pcl_io pcl_filters pcl_kdtree nlohmann_json::nlohmann_json)
target_include_directories(trajlib_dog_io SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(trajlib_dog_io PRIVATE ${PCL_DEFINITIONS})
trajlib_warnings(trajlib_dog_io)
