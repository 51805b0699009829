# trajlib-dog: the LittleDog client (`walk` runs footsteps in the MuJoCo world).
# May depend on: trajlib_dog_sim, trajlib_dog, CLI11, nlohmann_json. No server needed yet.
add_executable(trajlib-dog trajlib_dog_main.cc)
target_link_libraries(trajlib-dog PRIVATE trajlib_dog_sim trajlib_dog CLI11::CLI11
                                          nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib-dog)
