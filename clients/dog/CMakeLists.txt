# trajlib_dog_client: the robot-side loop of a LittleDog run through the server (thesis 3.4.2),
# callable from tests and experiments; and the `trajlib-dog` client (`walk` runs footsteps
# without a server, `run` crosses a stored terrain through it).
# May depend on: trajlib_client, trajlib_dog_sim, trajlib_dog, trajlib_dog_io (terrain files, run
# traces), trajlib_dds (UseConfigFile), CLI11, nlohmann_json.
add_library(trajlib_dog_client STATIC
  dog_run.cc
  dog_run.h
  dog_run_json.h
  step_backups.cc
  step_backups.h
  step_repeats.cc
  step_repeats.h
)
target_link_libraries(trajlib_dog_client PUBLIC trajlib_client trajlib_dog_sim trajlib_dog
                                                trajlib_dog_io)
trajlib_warnings(trajlib_dog_client)

add_executable(trajlib-dog trajlib_dog_main.cc demo_command.cc demo_command.h run_command.cc
                           run_command.h walk_command.cc walk_command.h)
target_link_libraries(trajlib-dog PRIVATE trajlib_dog_client trajlib_dog_sim trajlib_dog
                                          trajlib_dog_io trajlib_dds CLI11::CLI11
                                          nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib-dog)

