# Integration tests run the real trajlib-server and trajlib executables.
trajlib_test(integration_tests SOURCES server_test.cc servers_test.cc
             LIBS trajlib_client trajlib_dds nlohmann_json::nlohmann_json)
add_dependencies(integration_tests trajlib-server trajlib)
trajlib_test(maze_integration_tests SOURCES maze_test.cc
             LIBS trajlib_maze_client trajlib_client nlohmann_json::nlohmann_json)
add_dependencies(maze_integration_tests trajlib-server trajlib-maze exp-maze-learning)
# The LittleDog client: runs in the MuJoCo world through the server (thesis 3.4).
trajlib_test(dog_integration_tests SOURCES dog_test.cc
             LIBS trajlib_dog_client trajlib_client nlohmann_json::nlohmann_json)
add_dependencies(dog_integration_tests trajlib-server trajlib-dog trajlib)
