# trajlib_maze_planning: marble maze planners (A* of thesis 3.3.1; OMPL's control planners to
# come), library growth and model update. May depend on: trajlib_maze_driver, trajlib_records,
# nanoflann. No DDS, no SQLite.
add_library(trajlib_maze_planning STATIC
  astar_planner.cc
  astar_planner.h
  library_growth.cc
  library_growth.h
  ompl_planner.cc
  ompl_planner.h
  planner.h
  planner_presets.cc
  planner_presets.h
  updated_model.cc
  updated_model.h
)
# OMPL's headers stay inside ompl_planner.cc.
target_include_directories(trajlib_maze_planning SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(trajlib_maze_planning PUBLIC trajlib_maze_driver trajlib_records
                                            PRIVATE ${OMPL_LIBRARIES} nanoflann::nanoflann)
trajlib_warnings(trajlib_maze_planning)
