trajlib_test(clients_tests SOURCES library_file_test.cc render_test.cc dog_render_test.cc
             LIBS trajlib_cli PkgConfig::CAIRO)

# `trajlib render --terrain-file` (clients/cli/dog_render_command.cc), run as the built program.
# The experiments' own servers (clients/common/own_server.h).
trajlib_test(clients_own_server_tests SOURCES own_server_test.cc LIBS trajlib_client)
# The typed client's call options (clients/common/client.h) against a stand-in server.
trajlib_test(clients_client_tests SOURCES client_test.cc count_allocations.cc
             LIBS trajlib_client trajlib_dds)

trajlib_test(clients_dog_render_command_tests SOURCES dog_render_command_test.cc
             LIBS trajlib_cli)
add_dependencies(clients_dog_render_command_tests trajlib)

# Figs 2.4-2.7 (clients/cli/transfer_plot.h) and `trajlib render --transfer-results`.
trajlib_test(clients_transfer_plot_tests SOURCES transfer_plot_test.cc LIBS trajlib_cli)
add_dependencies(clients_transfer_plot_tests trajlib)

# The step library's repeat rules (clients/dog/step_repeats.h).
trajlib_test(clients_dog_repeat_tests SOURCES step_repeats_test.cc LIBS trajlib_dog_client)
# Undoing steps when no plan is found (clients/dog/step_backups.h).
trajlib_test(clients_dog_backup_tests SOURCES step_backups_test.cc LIBS trajlib_dog_client)
