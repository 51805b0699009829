# idl/: Status.
trajlib_test(idl_tests SOURCES status_test.cc LIBS trajlib_records)
