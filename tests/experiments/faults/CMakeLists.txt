# The fault experiments: the server killed, starved of disk, and on a lossy network.

# trajlib_fault_experiments: a server child process to kill and restart, and the cases.
# May depend on: trajlib_client, trajlib_storage, trajlib_records, trajlib_bench_support, SQLite,
# nlohmann_json.
add_library(trajlib_fault_experiments STATIC
  call_counts.h
  disk_full.cc
  disk_full.h
  fleet_load.cc
  fleet_load.h
  flood_run.cc
  flood_run.h
  kill_rounds.cc
  kill_rounds.h
  loss_run.cc
  loss_run.h
  proc_usage.h
  restart_run.cc
  restart_run.h
  robot_process.cc
  robot_process.h
  server_child.cc
  server_child.h
)
target_link_libraries(trajlib_fault_experiments PUBLIC trajlib_client trajlib_records
                                                PRIVATE trajlib_storage trajlib_bench_support
                                                        SQLite::SQLite3
                                                        nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib_fault_experiments)

# exp-faults: kill -9 rounds, packet loss, a full disk (tests/experiments/RESULTS.md, "Faults").
add_executable(exp-faults exp_faults_main.cc)
target_link_libraries(exp-faults PRIVATE trajlib_fault_experiments trajlib_experiment_support
                                         trajlib_client CLI11::CLI11 nlohmann_json::nlohmann_json)
add_dependencies(exp-faults trajlib-server)
trajlib_warnings(exp-faults)
