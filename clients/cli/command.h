// One `trajlib` command as main() runs it: the subcommand that selects it and the stages it goes
// through. Each command's file builds its Command (options, setup, run) in one function.
#pragma once

#include <functional>
#include <optional>

#include "idl/status.h"

namespace CLI {
class App;
}  // namespace CLI

namespace trajlib::client {
class Client;
}  // namespace trajlib::client

namespace trajlib::cli {

/// A command's stages, in the order main() calls them once its subcommand was chosen. Each
/// prints its result on stdout (with `as_json` one JSON document, client::PrintJson, ids as
/// strings) and returns the first error, printing nothing then: main() reports it as the one
/// line "trajlib: CODE: message" on stderr and, with `as_json`, as the document {"error":
/// {"code", "message"}} on stdout (exit status 1). The closures own the command's options,
/// which the command line fills when it is parsed.
struct Command {
  CLI::App* app = nullptr;  ///< the subcommand; the command runs when it was chosen
  /// Set for a command that can run without the server (no DDS, no connection options
  /// checked): its result, or std::nullopt when its options need the server after all.
  std::function<std::optional<Status>(bool as_json)> run_local;
  /// Set for a command with local input (files, numbers): reads and checks it before anything
  /// connects, so that a malformed file never reaches the server.
  std::function<Status()> prepare;
  /// Runs the command against the server.
  std::function<Status(client::Client& client, bool as_json)> run;
};

}  // namespace trajlib::cli
