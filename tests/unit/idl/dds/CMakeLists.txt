# idl/dds: request/reply over DDS (routing, retries, exactly-once, workers).
trajlib_test(dds_tests SOURCES rpc_test.cc LIBS trajlib_dds)
