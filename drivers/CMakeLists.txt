# drivers/: robot worlds.
#   maze/      marble model, layouts, simulator (trajlib_maze_driver)
#   maze/rig/  the MuJoCo hardware stand-in of the maze (trajlib_maze_rig)
#   dog/       LittleDog model, kinematics, terrains (trajlib_dog)
#   dog/io/    terrain point clouds (PCL) and run traces (trajlib_dog_io)
#   dog/sim/   the MuJoCo LittleDog world, step execution and controllers (trajlib_dog_sim)
# MuJoCo, PCL and FCL headers stay inside the .cc files of the targets that need them.
add_subdirectory(maze)
add_subdirectory(maze/rig)
add_subdirectory(dog)
add_subdirectory(dog/io)
add_subdirectory(dog/sim)
