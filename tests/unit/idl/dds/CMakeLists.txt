# idl/dds: request/reply over DDS (routing, retries, exactly-once, workers), the servers'
# announcements and the clients' one-server check.
trajlib_test(dds_tests SOURCES request_router_test.cc rpc_test.cc security_test.cc server_announce_test.cc
             LIBS trajlib_dds)
