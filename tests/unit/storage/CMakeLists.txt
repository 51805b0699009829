# Unit tests of trajlib_storage; the SQLite store tests also open the files directly to damage them.
trajlib_test(storage_tests
  SOURCES sqlite_store_test.cc validate_test.cc
  LIBS trajlib_storage SQLite::SQLite3 Threads::Threads
)
