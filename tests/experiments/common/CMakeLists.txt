# trajlib_experiment_support: a trajlib-server child process on a DDS domain of its own, for the
# experiment programs that run robots through a server (exp-maze-learning, exp-dog-table31).
# May depend on: trajlib_client, trajlib_dds, trajlib_records.
add_library(trajlib_experiment_support STATIC
  own_server.cc
  own_server.h
)
target_link_libraries(trajlib_experiment_support PUBLIC trajlib_records
                                                 PRIVATE trajlib_client trajlib_dds)
trajlib_warnings(trajlib_experiment_support)

if(TRAJLIB_BUILD_TESTS)
  # The experiments' domain reservation and child server.
  trajlib_test(experiment_support_tests SOURCES own_server_test.cc
               LIBS trajlib_experiment_support trajlib_client)
endif()
