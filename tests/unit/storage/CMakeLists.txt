# Unit tests of trajlib_storage: the Store contract on both backends, and what only SQLite has
# (these tests also open the files directly to damage them).
trajlib_test(storage_tests
  SOURCES sqlite_store_test.cc store_contract_test.cc store_test_support.cc validate_test.cc
  LIBS trajlib_storage SQLite::SQLite3 PkgConfig::PQXX Threads::Threads
)
