# Integration tests run the real trajlib-server and trajlib executables.
trajlib_test(integration_tests SOURCES server_test.cc servers_test.cc security_test.cc
             metrics_test.cc
             LIBS trajlib_client trajlib_dds nlohmann_json::nlohmann_json PkgConfig::HTTPLIB)
add_dependencies(integration_tests trajlib-server trajlib)
# Backup under load and verification: the server, a second server on the copy, the CLI, and
# copies damaged with SQLite's API. The server on a PostgreSQL store (TRAJLIB_TEST_POSTGRESQL).
trajlib_test(store_integration_tests SOURCES backup_test.cc postgres_server_test.cc
             LIBS trajlib_client trajlib_dog SQLite::SQLite3 PkgConfig::PQXX nlohmann_json::nlohmann_json)
add_dependencies(store_integration_tests trajlib-server trajlib)
trajlib_test(maze_integration_tests SOURCES maze_test.cc
             LIBS trajlib_maze_client trajlib_client nlohmann_json::nlohmann_json)
add_dependencies(maze_integration_tests trajlib-server trajlib-maze exp-maze-learning)
# The LittleDog client: runs in the MuJoCo world through the server (thesis 3.4).
trajlib_test(dog_integration_tests SOURCES dog_test.cc
             LIBS trajlib_dog_client trajlib_client nlohmann_json::nlohmann_json)
add_dependencies(dog_integration_tests trajlib-server trajlib-dog trajlib)
# Transfer of dog libraries to new terrain and the search over them (thesis 4.4), over DDS.
trajlib_test(transfer_integration_tests SOURCES transfer_test.cc
             LIBS trajlib_client trajlib_dds trajlib_dog nlohmann_json::nlohmann_json)
add_dependencies(transfer_integration_tests trajlib-server trajlib)
# --json everywhere: every command of trajlib, trajlib-maze, trajlib-dog and the exp-* programs,
# run as the built programs, prints one document on success and on error.
trajlib_test(cli_json_integration_tests SOURCES cli_json_test.cc
             LIBS trajlib_client nlohmann_json::nlohmann_json)
add_dependencies(cli_json_integration_tests trajlib-server trajlib trajlib-maze trajlib-dog
                 exp-dp-library exp-dp-transfer exp-maze-compare exp-dog-rocks exp-dog-table31
                 exp-maze-learning exp-maze-sweep exp-dog-gap exp-dog-barrier exp-demos
                 exp-transfer exp-faults exp-transfer-batch)

# What the programs tell a person: progress on a terminal, counted nouns, flags, units.
trajlib_test(cli_messages_tests SOURCES cli_messages_test.cc
             LIBS trajlib_client trajlib_dog nlohmann_json::nlohmann_json)
add_dependencies(cli_messages_tests trajlib-server trajlib trajlib-maze trajlib-dog)

# Hostile input: a table of bad requests to every service, each answered with its documented
# error, the server serving on and the store file byte-for-byte unchanged.
trajlib_test(hostile_input_integration_tests SOURCES hostile_input_test.cc
             LIBS trajlib_client trajlib_dds trajlib_dog trajlib_maze_driver SQLite::SQLite3
                  nlohmann_json::nlohmann_json)
add_dependencies(hostile_input_integration_tests trajlib-server trajlib)

# Faults: the server killed during mutations, a full disk during an import, a lossy network
# (exp-faults, run as a program, in short runs).
trajlib_test(faults_integration_tests SOURCES faults_test.cc
             LIBS trajlib_client nlohmann_json::nlohmann_json)
add_dependencies(faults_integration_tests trajlib-server exp-faults)

# The Fast DDS client on the fixed contract (clients/fastdds) against the real server: only
# when Fast DDS is installed and trajlib-fastdds is built.
if(TARGET trajlib-fastdds)
  trajlib_test(fastdds_integration_tests SOURCES fastdds_test.cc
               LIBS nlohmann_json::nlohmann_json)
  add_dependencies(fastdds_integration_tests trajlib-server trajlib trajlib-fastdds)
endif()
