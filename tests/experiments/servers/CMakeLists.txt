# exp-servers: several trajlib-servers sharing one PostgreSQL store (tests/experiments/RESULTS.md,
# "Several servers on one PostgreSQL store").
add_executable(exp-servers exp_servers_main.cc)
target_link_libraries(exp-servers PRIVATE trajlib_fault_experiments trajlib_experiment_support
                                           trajlib_bench_support
                                           trajlib_client PkgConfig::PQXX CLI11::CLI11
                                           nlohmann_json::nlohmann_json)
add_dependencies(exp-servers trajlib-server)
trajlib_warnings(exp-servers)
