// Copying a store's rows between databases (see sql_copy.h).
#include "storage/sql_copy.h"

#include <cstddef>
#include <string>

namespace trajlib::storage {
namespace {

enum class Kind { kInt, kDouble, kText, kBlob };

struct Column {
  const char* name;
  Kind kind;
};

struct Table {
  const char* name;
  const char* select;  // the columns in `columns`' order
  const char* insert;
  std::initializer_list<Column> columns;
};

// Parents first (trajectories and observations name their library).
const Table kTables[] = {
    {"libraries",
     "SELECT name, version, checksum, record, next_trajectory_id FROM libraries",
     "INSERT INTO libraries (name, version, checksum, record, next_trajectory_id)"
     " VALUES (?1, ?2, ?3, ?4, ?5)",
     {{"name", Kind::kText},
      {"version", Kind::kInt},
      {"checksum", Kind::kInt},
      {"record", Kind::kBlob},
      {"next_trajectory_id", Kind::kInt}}},
    {"trajectories",
     "SELECT library, id, pairs, checksum, record FROM trajectories",
     "INSERT INTO trajectories (library, id, pairs, checksum, record) VALUES (?1, ?2, ?3, ?4, ?5)",
     {{"library", Kind::kText},
      {"id", Kind::kInt},
      {"pairs", Kind::kInt},
      {"checksum", Kind::kInt},
      {"record", Kind::kBlob}}},
    {"observations",
     "SELECT library, id, count, checksum, record FROM observations",
     "INSERT INTO observations (library, id, count, checksum, record) VALUES (?1, ?2, ?3, ?4, ?5)",
     {{"library", Kind::kText},
      {"id", Kind::kInt},
      {"count", Kind::kInt},
      {"checksum", Kind::kInt},
      {"record", Kind::kBlob}}},
    {"terrains",
     "SELECT name, checksum, nx, ny, min_height, max_height, summary_checksum, summary,"
     " record_bytes, record FROM terrains",
     "INSERT INTO terrains (name, checksum, nx, ny, min_height, max_height, summary_checksum,"
     " summary, record_bytes, record) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
     {{"name", Kind::kText},
      {"checksum", Kind::kInt},
      {"nx", Kind::kInt},
      {"ny", Kind::kInt},
      {"min_height", Kind::kDouble},
      {"max_height", Kind::kDouble},
      {"summary_checksum", Kind::kInt},
      {"summary", Kind::kBlob},
      {"record_bytes", Kind::kInt},
      {"record", Kind::kBlob}}},
    {"answers",
     "SELECT client, request, applied_unix_ms, checksum, record FROM answers",
     "INSERT INTO answers (client, request, applied_unix_ms, checksum, record)"
     " VALUES (?1, ?2, ?3, ?4, ?5)",
     {{"client", Kind::kInt},
      {"request", Kind::kInt},
      {"applied_unix_ms", Kind::kInt},
      {"checksum", Kind::kInt},
      {"record", Kind::kBlob}}},
    {"transfer_bases",
     "SELECT name, version, checksum, record FROM transfer_bases",
     "INSERT INTO transfer_bases (name, version, checksum, record) VALUES (?1, ?2, ?3, ?4)",
     {{"name", Kind::kText},
      {"version", Kind::kInt},
      {"checksum", Kind::kInt},
      {"record", Kind::kBlob}}},
};

Status CopyTable(const Table& table, SqlSession& from, SqlSession& to) {
  const std::string reading = std::string("reading table ") + table.name;
  const std::string writing = std::string("writing table ") + table.name;
  TRAJLIB_ASSIGN_OR_RETURN(Query rows, from.Prepare(table.select));
  while (true) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool row, rows.Step(reading));
    if (!row) return Status::Ok();
    TRAJLIB_ASSIGN_OR_RETURN(Query insert, to.Prepare(table.insert));
    int i = 0;
    for (const Column& c : table.columns) {
      switch (c.kind) {
        case Kind::kInt:
          insert.Bind(i + 1, rows.Int(i));
          break;
        case Kind::kDouble:
          insert.BindDouble(i + 1, rows.Double(i));
          break;
        case Kind::kText:
          insert.BindText(i + 1, rows.Text(i));
          break;
        case Kind::kBlob:
          insert.BindBlob(i + 1, rows.Blob(i));  // alive until the next Step of `rows`
          break;
      }
      ++i;
    }
    TRAJLIB_ASSIGN_OR_RETURN(const bool more, insert.Step(writing));
    (void)more;
  }
}

}  // namespace

Status CopyRecords(SqlSession& from, SqlSession& to) {
  for (const Table& table : kTables) TRAJLIB_RETURN_IF_ERROR(CopyTable(table, from, to));
  return Status::Ok();
}

}  // namespace trajlib::storage
