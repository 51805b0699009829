// The `trajlib` commands that ask the server rather than change it: status, query. Each prints
// its answer (one JSON document with --json); errors as Command says.
#pragma once

#include "clients/cli/command.h"

namespace trajlib::cli {

/// `trajlib status`: the server's version, store, library count, uptime and policy queries.
Command StatusCommand(CLI::App& app);

/// `trajlib query NAME --state S`: the action a library's policy answers in state S
/// (comma-separated numbers by the rules of the maze CSV's fields, checked before connecting),
/// with the answering segment and its distance.
Command QueryCommand(CLI::App& app);

}  // namespace trajlib::cli
