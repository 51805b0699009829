# The LittleDog experiments: plan-then-execute rocks crossings and thesis table 3.1.

# trajlib_dog_experiments: a footstep plan over a seeded course executed in the MuJoCo world,
# joystick scripts made from footstep sequences, and the gap-crossing script.
# May depend on: trajlib_dog_planning, trajlib_dog_sim, trajlib_dog.
add_library(trajlib_dog_experiments STATIC
  demo_barrier.cc
  demo_barrier.h
  demo_crawl.cc
  demo_crawl.h
  gap_crossing.cc
  gap_crossing.h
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

# exp-dog-gap: the gap-crossing script per course seed, run for world seeds 1..N.
add_executable(exp-dog-gap exp_dog_gap_main.cc)
target_link_libraries(exp-dog-gap PRIVATE trajlib_dog_experiments CLI11::CLI11
                                          nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dog-gap)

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

# exp-demos: every shipped demonstration recorded, uploaded and played back (thesis 4.3), and the
# planner alone on the gap and barrier courses.
add_executable(exp-demos exp_demos_main.cc)
target_link_libraries(exp-demos PRIVATE trajlib_dog_client trajlib_client
                                        trajlib_experiment_support CLI11::CLI11
                                        nlohmann_json::nlohmann_json)
target_compile_definitions(exp-demos PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(exp-demos trajlib-server)
trajlib_warnings(exp-demos)

# exp-transfer: library transfer figures (thesis 4.4): the basis's energy curve, self-matching,
# the search on a given course (transfer_course.h) and its MuJoCo runs (transfer_run.h), the
# modified terrain (transfer_modified.h), and Algorithm 2's thesis cases (transfer_cases.h).
add_executable(exp-transfer exp_transfer_main.cc transfer_cases.cc transfer_cases.h
                            transfer_course.cc transfer_course.h
                            transfer_demos.cc transfer_demos.h
                            transfer_modified.cc transfer_modified.h transfer_run.cc transfer_run.h)
target_link_libraries(exp-transfer PRIVATE trajlib_dog_transfer trajlib_dog_sim trajlib_dog_io
                                           trajlib_service trajlib_dog_planning
                                           trajlib_dog_client trajlib_client
                                           trajlib_experiment_support CLI11::CLI11
                                           nlohmann_json::nlohmann_json)
target_compile_definitions(exp-transfer PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(exp-transfer trajlib-server)
trajlib_warnings(exp-transfer)

# exp-transfer-batch: a batch transfer of the shipped demonstrations onto generated terrains on a
# server of its own, timed against the same work as separate requests one terrain after another.
add_executable(exp-transfer-batch exp_transfer_batch_main.cc transfer_demos.cc transfer_demos.h)
target_link_libraries(exp-transfer-batch PRIVATE trajlib_dog_sim trajlib_service trajlib_client
                                                 trajlib_experiment_support trajlib_bench_support
                                                 CLI11::CLI11
                                                 nlohmann_json::nlohmann_json)
target_compile_definitions(exp-transfer-batch PRIVATE TRAJLIB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(exp-transfer-batch trajlib-server)
trajlib_warnings(exp-transfer-batch)

if(TRAJLIB_BUILD_TESTS)
  # Plan-then-execute on a seeded rocks course (MuJoCo).
  trajlib_test(dog_rocks_crossing_tests SOURCES rocks_crossing_test.cc LIBS trajlib_dog_experiments)
  # The gap's trench found on its course, the crossing script accepted by the player, and the
  # shipped seed-1 script crossing in MuJoCo.
  trajlib_test(dog_gap_crossing_tests SOURCES gap_crossing_test.cc LIBS trajlib_dog_experiments)

  # The barrier script: finding the barrier, link clearance, the footstep sequence, and the
  # shipped barrier crossing in MuJoCo (world seed 1).
  trajlib_test(dog_barrier_script_tests SOURCES demo_barrier_test.cc LIBS trajlib_dog_experiments)
endif()
