# drivers/: robot worlds. maze/ now; dog/ with the LittleDog issue.
add_subdirectory(maze)
