# trajlib_client: typed client calls with deadlines and retries; and, header-only for the
# programs (which link CLI11 and nlohmann-json), their command line and JSON output.
# May depend on: trajlib_dds, trajlib_records, CLI11, nlohmann_json.
add_library(trajlib_client STATIC
  client.cc
  client.h
  command_line.h
  json_output.h
  progress.cc
  progress.h
)
target_link_libraries(trajlib_client PUBLIC trajlib_records PRIVATE trajlib_dds)
trajlib_warnings(trajlib_client)
