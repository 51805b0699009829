# clients/dog: the step library's repeat rules and the demonstrated steps' successor rule,
# undoing steps when no plan is found, and the trajlib-dog command line (walk, demo) run as the
# built program.
trajlib_test(clients_dog_repeat_tests SOURCES step_repeats_test.cc successor_rule_test.cc
  LIBS trajlib_dog_client)
trajlib_test(clients_dog_backup_tests SOURCES step_backups_test.cc LIBS trajlib_dog_client)
trajlib_test(dog_sim_cli_tests SOURCES trajlib_dog_cli_test.cc trajlib_dog_demo_cli_test.cc
  LIBS trajlib_dog nlohmann_json::nlohmann_json)
add_dependencies(dog_sim_cli_tests trajlib-dog)
