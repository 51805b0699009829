# Integration tests run the real trajlib-server and trajlib executables.
trajlib_test(integration_tests SOURCES server_test.cc
             LIBS trajlib_client trajlib_dds nlohmann_json::nlohmann_json)
add_dependencies(integration_tests trajlib-server trajlib)
