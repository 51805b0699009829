add_subdirectory(core)
add_subdirectory(maze)
add_subdirectory(maze/dp)
add_subdirectory(service)
