// The `trajlib` commands on the server's store as a whole: backup and verify.
#pragma once

#include "clients/cli/command.h"

namespace trajlib::cli {

/// `trajlib backup -o FILE [--force]`: the server writes a consistent copy of its store (one
/// committed version, while it serves) to FILE on the server's host. FILE must be absolute, its
/// folder exist and be writable by the server; an existing FILE is refused unless --force.
/// Prints the path, bytes, libraries (name and version each) and the snapshot's time.
Command BackupCommand(CLI::App& app);

/// `trajlib verify [--store FILE]`: every record of the server's store checked (through the
/// server), or of the store file FILE, opened read-only without a server (also one a server
/// serves: it reads one committed version and changes nothing). Prints the counts checked; on
/// damage fails with DATA_LOSS naming each damaged record by library and trajectory (exit 1).
Command VerifyCommand(CLI::App& app);

}  // namespace trajlib::cli
