# trajlib_storage: the Store interface and its SQLite and PostgreSQL implementations.
# May depend on: trajlib_records (records.proto, Status), SQLite, libpqxx.
add_library(trajlib_storage STATIC
  checksum.h
  clock.h
  postgres_store.cc
  postgres_store.h
  sqlite_check.cc
  sqlite_check.h
  sqlite_handles.h
  sqlite_session.cc
  sqlite_session.h
  sqlite_store.cc
  sqlite_store.h
  sql_copy.cc
  sql_copy.h
  sql_session.h
  sql_store.cc
  sql_work.cc
  sql_verify.cc
  sql_verify.h
  sql_store.h
  store.h
  validate.cc
)
target_link_libraries(trajlib_storage PUBLIC trajlib_records PRIVATE SQLite::SQLite3 PkgConfig::PQXX)
trajlib_warnings(trajlib_storage)
