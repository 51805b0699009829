add_subdirectory(core)
add_subdirectory(maze)
add_subdirectory(service)
