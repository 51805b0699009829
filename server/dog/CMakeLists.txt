# trajlib_dog_planning: the LittleDog footstep planner (ARA* over stance states, thesis 3.4.1;
# the stance geometry and safety monitor it checks against live in trajlib_dog). May depend on: trajlib_dog, trajlib_records, Eigen. No DDS, no SQLite,
# no MuJoCo.
add_library(trajlib_dog_planning STATIC
  foothold_cost.cc
  foothold_cost.h
  footstep_plan.cc
  footstep_plan.h
  footstep_planner.cc
  footstep_planner.h
)
target_link_libraries(trajlib_dog_planning PUBLIC trajlib_dog trajlib_records Eigen3::Eigen)
trajlib_warnings(trajlib_dog_planning)

# trajlib_dog_experiments: plan-then-execute experiments that join the planner and the MuJoCo
# world (issue 5's rocks crossing). Experiment code only: no server or client links it.
add_library(trajlib_dog_experiments STATIC
  rocks_crossing.cc
  rocks_crossing.h
)
target_link_libraries(trajlib_dog_experiments PUBLIC trajlib_dog_planning trajlib_dog_sim)
trajlib_warnings(trajlib_dog_experiments)

# exp-dog-rocks: the rocks-crossing figure (seeds 1..N, per-seed table and totals).
add_executable(exp-dog-rocks exp_dog_rocks_main.cc)
target_link_libraries(exp-dog-rocks PRIVATE trajlib_dog_experiments CLI11::CLI11
                                            nlohmann_json::nlohmann_json)
trajlib_warnings(exp-dog-rocks)
