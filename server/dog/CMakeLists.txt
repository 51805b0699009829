# trajlib_dog_planning: the LittleDog footstep planner (ARA* over stance states, thesis 3.4.1;
# the stance geometry and safety monitor it checks against live in trajlib_dog).
# May depend on: trajlib_dog, trajlib_records, Eigen. No DDS, no SQLite, no MuJoCo, no PCL.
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

