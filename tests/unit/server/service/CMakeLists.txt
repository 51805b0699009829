trajlib_test(service_tests SOURCES handlers_test.cc dog_handlers_test.cc demo_handler_test.cc
             library_registry_test.cc metrics_test.cc
             lru_cache_test.cc roles_test.cc transfer_handler_test.cc transfer_ops_test.cc
             grow_handler_test.cc
             LIBS trajlib_service SQLite::SQLite3)
