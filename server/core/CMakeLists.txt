# trajlib_core: libraries in memory and the nearest-neighbour policy (metric, discounts,
# penalties). May depend on: trajlib_records, nanoflann. No DDS, no SQLite.
add_library(trajlib_core STATIC
  metric.cc
  metric.h
  policy_library.cc
  policy_library.h
  segment_block.cc
  segment_block.h
  tracking.cc
  tracking.h
)
target_link_libraries(trajlib_core PUBLIC trajlib_records PRIVATE nanoflann::nanoflann)
trajlib_warnings(trajlib_core)
