// trajlib: the command line to a trajlib server (status, libraries, import/export, queries).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "clients/cli/command.h"
#include "clients/cli/demo_command.h"
#include "clients/cli/library_commands.h"
#include "clients/cli/render_command.h"
#include "clients/cli/server_commands.h"
#include "clients/cli/store_commands.h"
#include "clients/cli/terrain_command.h"
#include "clients/cli/transfer_command.h"
#include "clients/common/client.h"
#include "clients/common/command_line.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "idl/dds/participant.h"
#include "idl/dds/security.h"

namespace {

using trajlib::Status;
using trajlib::cli::Command;

/// The options every command takes, before or after it.
struct GlobalOptions {
  trajlib::client::ClientOptions client;
  std::string config;    ///< Cyclone DDS XML (empty: $CYCLONEDDS_URI)
  std::string security;  ///< security folder (empty: DDS Security off)
  double timeout_s = 10;
  bool as_json = false;
};

void AddGlobalOptions(CLI::App& app, GlobalOptions* g) {
  app.add_option("--domain", g->client.domain, "DDS domain id of the server")
      ->capture_default_str();
  app.add_option("--config", g->config, "Cyclone DDS XML configuration (default: $CYCLONEDDS_URI)");
  app.add_option("--security", g->security,
                 "this client's security folder (deploy/security/make-certs DIR/robot, "
                 "DIR/operator or DIR/admin): DDS Security on");
  app.add_option("--timeout", g->timeout_s, "seconds to wait for the server")
      ->capture_default_str();
  app.add_flag("--json", g->as_json, "print one JSON document on stdout");
}

/// 0, or 1 with the error reported (ReportError: its line on stderr, with --json its document).
int Exit(const Status& s, bool as_json) {
  return s.ok() ? 0 : trajlib::client::ReportError("trajlib", s, as_json);
}

/// The DDS configuration and the client's deadlines from the global options.
Status Configure(GlobalOptions* g) {
  if (!g->config.empty()) TRAJLIB_RETURN_IF_ERROR(trajlib::dds::UseConfigFile(g->config));
  if (!g->security.empty()) TRAJLIB_RETURN_IF_ERROR(trajlib::dds::UseSecurity(g->security, false));
  if (!(g->timeout_s >= 0.001 && g->timeout_s <= 86400)) {
    return Status::InvalidArgument("--timeout must be between 0.001 and 86400 s");
  }
  g->client.connect_timeout = std::chrono::milliseconds(static_cast<int64_t>(g->timeout_s * 1000));
  g->client.call_timeout = g->client.connect_timeout * 3;
  // On a terminal, a line that says what the command waits for instead of silence.
  g->client.on_server_wait = trajlib::client::ServerWaitProgress(
      trajlib::client::Progress::OnStderr(), g->client.domain, g->client.connect_timeout);
  return Status::Ok();
}

/// Runs the chosen command: without the server when it can, else its local input first, then
/// the connection, then the command.
Status Run(const Command& command, GlobalOptions* g) {
  if (command.run_local) {
    if (std::optional<Status> done = command.run_local(g->as_json)) return *done;
  }
  TRAJLIB_RETURN_IF_ERROR(Configure(g));
  if (command.prepare) TRAJLIB_RETURN_IF_ERROR(command.prepare());
  TRAJLIB_ASSIGN_OR_RETURN(auto client, trajlib::client::Client::Connect(g->client));
  return command.run(*client, g->as_json);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "trajlib: inspect and change the libraries of a trajlib server, and query its "
      "policies.\nExit status 0 on success; otherwise 1 and one line on stderr (with --json "
      "also {\"error\": {\"code\", \"message\"}} on stdout)."};
  app.require_subcommand(1);
  app.fallthrough();  // global options (--json, --domain, ...) may follow the subcommand
  GlobalOptions global;
  AddGlobalOptions(app, &global);
  namespace cli = trajlib::cli;
  const std::vector<Command> commands = {
      cli::StatusCommand(app),  cli::ListCommand(app),   cli::ShowCommand(app),
      cli::RemoveCommand(app),  cli::ImportCommand(app), cli::AddCommand(app),
      cli::ExportCommand(app),  cli::QueryCommand(app),  cli::RenderCommand(app),
      cli::TerrainCommand(app), cli::DemoCommand(app),   cli::TransferCommand(app),
      cli::SearchCommand(app),  cli::BackupCommand(app), cli::VerifyCommand(app)};
  constexpr const char* kFooter =
      "Options of every command, before or after it: --domain N, --config FILE, --security DIR, "
      "--timeout S, --json (see trajlib --help).";
  for (const Command& command : commands) {
    command.app->footer(kFooter);
    for (CLI::App* sub : command.app->get_subcommands({})) sub->footer(kFooter);  // terrain's
  }
  if (const auto exit = trajlib::client::ParseCommandLine(app, argc, argv, "trajlib")) {
    return *exit;
  }
  for (const Command& command : commands) {
    if (*command.app) return Exit(Run(command, &global), global.as_json);
  }
  return 0;
}
