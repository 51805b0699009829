# trajlib_storage: the Store interface and its SQLite implementation.
# May depend on: trajlib_records (records.proto, Status), SQLite.
add_library(trajlib_storage STATIC
  checksum.h
  sqlite_check.cc
  sqlite_check.h
  sqlite_handles.h
  sqlite_store.cc
  sqlite_store.h
  store.h
  validate.cc
)
target_link_libraries(trajlib_storage PUBLIC trajlib_records PRIVATE SQLite::SQLite3)
trajlib_warnings(trajlib_storage)
