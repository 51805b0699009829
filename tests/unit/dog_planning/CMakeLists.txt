# The LittleDog foothold cost and footstep planner (server/dog), one test file per source file.
trajlib_test(dog_planning_tests
  SOURCES foothold_cost_test.cc footstep_planner_test.cc
  LIBS trajlib_dog_planning)
# Plan-then-execute on a seeded rocks course (server/dog/rocks_crossing.h, MuJoCo).
trajlib_test(dog_rocks_crossing_tests SOURCES rocks_crossing_test.cc LIBS trajlib_dog_experiments)
