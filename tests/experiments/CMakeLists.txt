# Experiment programs: each reproduces a figure or table of the thesis (or checks a model against
# a closed form) and prints what it measured; tests/experiments/RESULTS.md holds the current
# figures and the commands that made them. Built into build/bin/; never run by ctest (their own
# code has unit tests here, which are).
add_subdirectory(common)
add_subdirectory(maze)
add_subdirectory(dog)
add_subdirectory(faults)
add_subdirectory(servers)
