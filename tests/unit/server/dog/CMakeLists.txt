# server/dog: the LittleDog foothold cost and footstep planner, one test file per source file.
trajlib_test(dog_planning_tests
  SOURCES foothold_cost_test.cc footstep_planner_test.cc
  LIBS trajlib_dog_planning)
