# clients/common: the typed client's call options against a stand-in server.
trajlib_test(clients_client_tests SOURCES client_test.cc count_allocations.cc
             LIBS trajlib_client trajlib_dds)
trajlib_test(clients_progress_tests SOURCES progress_test.cc LIBS trajlib_client)
trajlib_test(clients_command_line_tests SOURCES command_line_test.cc LIBS trajlib_client)
