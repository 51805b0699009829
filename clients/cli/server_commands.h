// The `trajlib` commands that ask the server rather than change it: status, query. Each prints
// its answer (one JSON document with --json); errors as Command says.
#pragma once

#include "clients/cli/command.h"

namespace trajlib::cli {

/// `trajlib status`: every server announced on the domain (id, store, host, pid, version,
/// uptime, shared store; with --json an array of objects, ids as decimal strings) and, from the
/// server that answers the status call, its library count and policy queries. Several servers
/// not all for a shared store are listed with a line saying that clients refuse them (exit 0:
/// the listing is the answer); no status call is made to them.
Command StatusCommand(CLI::App& app);

/// `trajlib query NAME --state S`: the action a library's policy answers in state S
/// (comma-separated numbers by the rules of the maze CSV's fields, checked before connecting),
/// with the answering segment and its distance.
Command QueryCommand(CLI::App& app);

}  // namespace trajlib::cli
