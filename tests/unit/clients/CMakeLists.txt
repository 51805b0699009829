trajlib_test(clients_tests SOURCES library_file_test.cc render_test.cc LIBS trajlib_cli PkgConfig::CAIRO)
