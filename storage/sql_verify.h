// Verification of every record of a store, in SQL over any SqlSession: what Store::Verify
// checks beyond the database's own check. Internal to trajlib_storage.
#pragma once

#include "records.pb.h"
#include "storage/sql_session.h"

namespace trajlib::storage {

/// Reads every row of the tables SqlStore keeps (sql_store.h) and adds one StoreDamage to
/// `report` for each record that fails its checksum, does not parse, does not match its row or
/// is invalid, and counts the records; a table that cannot be read is one `database` damage and
/// the check goes on. Runs inside the caller's read transaction on `session`: one committed
/// version.
void VerifyRecords(SqlSession& session, records::VerifyReport* report);

}  // namespace trajlib::storage
