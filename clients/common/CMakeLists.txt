# trajlib_client: typed client calls with deadlines and retries.
# May depend on: trajlib_dds, trajlib_records.
add_library(trajlib_client STATIC
  client.cc
  client.h
  command_line.h
  progress.cc
  progress.h
)
target_link_libraries(trajlib_client PUBLIC trajlib_records PRIVATE trajlib_dds)
trajlib_warnings(trajlib_client)
