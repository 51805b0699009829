# Benchmarks (not tests: never registered with ctest). Built into build/bin/ beside
# trajlib-server, which bench-policy-query and bench-library-append start.

# Seeded maze libraries, latency statistics, child processes and temporary folders.
add_library(trajlib_bench_support STATIC bench_support.cc bench_support.h pg_scratch.h uniform_maze.h)
target_link_libraries(trajlib_bench_support PUBLIC trajlib_core trajlib_records Threads::Threads)
target_include_directories(trajlib_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(trajlib_bench_support PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
trajlib_warnings(trajlib_bench_support)

# trajlib_bench(NAME SOURCES a.cc LIBS lib1 lib2): one benchmark executable in build/bin/.
function(trajlib_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE trajlib_bench_support ${B_LIBS} CLI11::CLI11
                                        nlohmann_json::nlohmann_json)
  trajlib_warnings(${name})
endfunction()

# Its dog libraries (bench_dog_libraries.h) are cut by trajlib_dog's segmentation.
trajlib_bench(bench-policy-query SOURCES bench_policy_query.cc bench_dog_libraries.cc
              bench_dog_libraries.h LIBS trajlib_core trajlib_storage trajlib_dds trajlib_dog)
add_dependencies(bench-policy-query trajlib-server bench-udp-floor)

trajlib_bench(bench-library-append SOURCES bench_library_append.cc
              LIBS trajlib_core trajlib_storage trajlib_dds trajlib_client)
add_dependencies(bench-library-append trajlib-server)

# nanoflann against FLANN (Debian libflann-dev, what PCL's KdTreeFLANN wraps): the FLANN::FLANN
# target comes with find_package(PCL) at the top level. (A pkg_check_modules(FLANN ...) here
# would cache FLANN_LIBRARIES with pkg-config's bare -lhdf5, which PCL's FindFLANN then picks
# up on the next configure and every PCL user fails to link.)
if(TARGET FLANN::FLANN)
  trajlib_bench(bench-kdtree SOURCES bench_kdtree.cc
                LIBS trajlib_core FLANN::FLANN nanoflann::nanoflann)
else()
  message(STATUS "FLANN::FLANN not found (with PCL): bench-kdtree is not built")
endif()

# A* with and without the action multiplier (thesis 3.3.1), and against OMPL's SST and RRT.
trajlib_bench(bench-maze-planner SOURCES bench_maze_planner.cc LIBS trajlib_maze_planning)
target_compile_definitions(bench-maze-planner PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The LittleDog footstep planner (server/dog) on seeded generated terrains.
trajlib_bench(bench-footstep-planner SOURCES bench_footstep_planner.cc LIBS trajlib_dog_planning)

# The machine's floor under bench-policy-query's many-process case: paced UDP round trips of N
# client processes to one echo process over loopback, no DDS.
trajlib_bench(bench-udp-floor SOURCES bench_udp_floor.cc)

# Transfer algorithm 2 with behaviour modification, with and without the swept-volume cache.
trajlib_bench(bench-alg2-cache SOURCES bench_alg2_cache.cc LIBS trajlib_dog_transfer)

# The two Store backends side by side: durable commits, import and load of a large library.
trajlib_bench(bench-store SOURCES bench_store.cc LIBS trajlib_storage PkgConfig::PQXX)
