trajlib_test(idl_tests SOURCES status_test.cc rpc_test.cc LIBS trajlib_dds)
