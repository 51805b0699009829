trajlib_test(core_tests SOURCES metric_test.cc policy_library_test.cc tracking_test.cc
             LIBS trajlib_core)
