trajlib_test(clients_tests SOURCES library_file_test.cc render_test.cc dog_render_test.cc
             LIBS trajlib_cli PkgConfig::CAIRO)

# `trajlib render --terrain-file` (clients/cli/dog_render_command.cc), run as the built program.
trajlib_test(clients_dog_render_command_tests SOURCES dog_render_command_test.cc
             LIBS trajlib_cli)
add_dependencies(clients_dog_render_command_tests trajlib)
