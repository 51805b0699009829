# The LittleDog experiments: plan-then-execute rocks crossings and thesis table 3.1.

# trajlib_dog_experiments: a footstep plan over a seeded course executed in the MuJoCo world, and
# joystick scripts made from footstep sequences.
# May depend on: trajlib_dog_planning, trajlib_dog_sim, trajlib_dog.
add_library(trajlib_dog_experiments STATIC
  demo_barrier.cc
  demo_barrier.h
  demo_crawl.cc
  demo_crawl.h
  rocks_crossing.cc
  rocks_crossing.h
)
target_link_libraries(trajlib_dog_experiments PUBLIC trajlib_dog_planning trajlib_dog_sim
                                                     trajlib_dog)
trajlib_warnings(trajlib_dog_experiments)

# exp-dog-rocks: the rocks-crossing figure (seeds 1..N, per-seed table and totals).
add_executable(exp-dog-rocks exp_dog_rocks_main.cc)
target_link_libraries(exp-dog-rocks PRIVATE trajlib_dog_experiments trajlib_dog_io CLI11::CLI11
                                            nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dog-rocks)

# exp-dog-barrier: the barrier demonstration (script generation, world seeds 1..N, clearances).
add_executable(exp-dog-barrier exp_dog_barrier_main.cc)
target_link_libraries(exp-dog-barrier PRIVATE trajlib_dog_experiments CLI11::CLI11
                                              nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dog-barrier)

# exp-dog-table31: thesis table 3.1, sequential against library execution on four start sets.
add_executable(exp-dog-table31 exp_dog_table31.cc)
target_link_libraries(exp-dog-table31 PRIVATE trajlib_dog_client trajlib_cli trajlib_client
                                              trajlib_experiment_support trajlib_dog_io
                                              CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(exp-dog-table31 trajlib-server)
trajlib_warnings(exp-dog-table31)

if(TRAJLIB_BUILD_TESTS)
  # Plan-then-execute on a seeded rocks course (MuJoCo).
  trajlib_test(dog_rocks_crossing_tests SOURCES rocks_crossing_test.cc LIBS trajlib_dog_experiments)
  # The barrier script's helpers: finding the barrier, link clearance (no MuJoCo run).
  trajlib_test(dog_barrier_script_tests SOURCES demo_barrier_test.cc LIBS trajlib_dog_experiments)
endif()
