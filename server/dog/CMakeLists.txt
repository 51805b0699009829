# trajlib_dog_planning: the LittleDog footstep planner (ARA* over stance states) and the safety
# monitor of thesis 3.4.1. May depend on: trajlib_dog, trajlib_records, Eigen. No DDS, no SQLite,
# no MuJoCo.
add_library(trajlib_dog_planning STATIC
  body_pose.cc
  body_pose.h
  foothold_cost.cc
  foothold_cost.h
  footstep_plan.cc
  footstep_plan.h
  footstep_planner.cc
  footstep_planner.h
  safety_monitor.cc
  safety_monitor.h
  stance.cc
  stance.h
)
target_link_libraries(trajlib_dog_planning PUBLIC trajlib_dog trajlib_records Eigen3::Eigen)
trajlib_warnings(trajlib_dog_planning)
