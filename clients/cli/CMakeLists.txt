# trajlib_cli (library files, maze and dog pictures) and the `trajlib` command line.
# May depend on: trajlib_client, trajlib_dds (UseConfigFile), trajlib_records,
# trajlib_maze_driver, trajlib_dog, trajlib_dog_io (point clouds, run traces), Cairo, CLI11,
# nlohmann_json.
add_library(trajlib_cli STATIC
  dog_render.cc
  dog_render.h
  legend.cc
  legend.h
  library_file.cc
  library_file.h
  picture.cc
  picture.h
  render.cc
  render.h
  transfer_plot.cc
  transfer_plot.h
)
target_link_libraries(trajlib_cli PUBLIC trajlib_records trajlib_maze_driver trajlib_dog trajlib_dog_io
                                  PRIVATE PkgConfig::CAIRO nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib_cli)

add_executable(trajlib trajlib_main.cc command.h demo_command.cc demo_command.h dog_render_command.cc dog_render_command.h
                       library_commands.cc library_commands.h render_command.cc render_command.h
                       server_commands.cc server_commands.h store_commands.cc store_commands.h
                       terrain_command.cc terrain_command.h
                       transfer_command.cc transfer_command.h)
target_link_libraries(trajlib PRIVATE trajlib_cli trajlib_client trajlib_dds trajlib_dog trajlib_dog_io
                                      trajlib_storage CLI11::CLI11
                                      nlohmann_json::nlohmann_json)
trajlib_warnings(trajlib)
