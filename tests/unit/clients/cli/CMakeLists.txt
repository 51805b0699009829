# clients/cli: library files, pictures (maze, dog, transfer figures), and the `trajlib` commands
# run as the built program.
trajlib_test(clients_tests SOURCES library_file_test.cc render_test.cc dog_render_test.cc
             LIBS trajlib_cli PkgConfig::CAIRO)
# `trajlib render --terrain-file`.
trajlib_test(clients_dog_render_command_tests SOURCES dog_render_command_test.cc
             LIBS trajlib_cli)
add_dependencies(clients_dog_render_command_tests trajlib)
# Figs 2.4-2.7 (transfer_plot.h) and `trajlib render --transfer-results`.
trajlib_test(clients_transfer_plot_tests SOURCES transfer_plot_test.cc
             LIBS trajlib_cli PkgConfig::CAIRO)
add_dependencies(clients_transfer_plot_tests trajlib)
# `trajlib terrain generate`.
trajlib_test(dog_terrain_command_tests SOURCES terrain_command_test.cc LIBS trajlib_dog_io)
add_dependencies(dog_terrain_command_tests trajlib)
