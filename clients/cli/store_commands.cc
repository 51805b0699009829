// `trajlib backup` and `trajlib verify` (see store_commands.h).
#include "clients/cli/store_commands.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "clients/common/client.h"
#include "clients/common/json_output.h"
#include "clients/common/progress.h"
#include "idl/plural.h"
#include "storage/postgres_store.h"
#include "storage/sqlite_store.h"

namespace trajlib::cli {
namespace {

using json = nlohmann::json;

std::string UtcTime(int64_t unix_ms) {
  const std::time_t seconds = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void PrintBackup(const records::BackupReport& r, bool as_json) {
  if (as_json) {
    json libraries = json::array();
    for (const records::LibrarySummary& s : r.libraries()) {
      libraries.push_back({{"name", s.library().name()},
                           {"version", s.library().version()},
                           {"trajectories", s.trajectories()},
                           {"pairs", s.pairs()}});
    }
    client::PrintJson(json{{"path", r.path()},
                           {"bytes", r.bytes()},
                           {"taken_unix_ms", r.taken_unix_ms()},
                           {"seconds", r.seconds()},
                           {"schema_version", r.schema_version()},
                           {"terrains", r.terrains()},
                           {"libraries", libraries}});
    return;
  }
  std::printf("%s: %llu bytes, %s, %s, as of %s (%.2f s)\n", r.path().c_str(),
              static_cast<unsigned long long>(r.bytes()),
              Plural(static_cast<uint64_t>(r.libraries_size()), "library", "libraries").c_str(),
              Plural(r.terrains(), "terrain").c_str(), UtcTime(r.taken_unix_ms()).c_str(),
              r.seconds());
  for (const records::LibrarySummary& s : r.libraries()) {
    std::printf("  %s version %llu, %s\n", s.library().name().c_str(),
                static_cast<unsigned long long>(s.library().version()),
                Plural(s.trajectories(), "trajectory", "trajectories").c_str());
  }
}

// The report, or DATA_LOSS naming every damaged record (the first 20 of them).
Status PrintVerify(const records::VerifyReport& r, bool as_json) {
  if (r.damage_size() > 0) {
    std::string message =
        r.store() + ": " + Plural(static_cast<uint64_t>(r.damage_size()), "damaged record") + ": ";
    constexpr int kNamed = 20;
    for (int i = 0; i < r.damage_size() && i < kNamed; ++i) {
      if (i > 0) message += "; ";
      message += r.damage(i).message();
    }
    if (r.damage_size() > kNamed)
      message += "; and " + std::to_string(r.damage_size() - kNamed) + " more";
    return Status::DataLoss(message);
  }
  if (as_json) {
    client::PrintJson(json{{"store", r.store()},
                           {"libraries", r.libraries()},
                           {"trajectories", r.trajectories()},
                           {"observation_batches", r.observation_batches()},
                           {"terrains", r.terrains()},
                           {"answers", r.answers()},
                           {"transfer_bases", r.transfer_bases()},
                           {"damage", json::array()}});
  } else {
    std::printf("%s: no damage in %s, %s, %s, %s, %s, %s\n", r.store().c_str(),
                Plural(r.libraries(), "library", "libraries").c_str(),
                Plural(r.trajectories(), "trajectory", "trajectories").c_str(),
                Plural(r.observation_batches(), "observation batch", "observation batches").c_str(),
                Plural(r.terrains(), "terrain").c_str(),
                Plural(r.answers(), "journaled answer").c_str(),
                Plural(r.transfer_bases(), "transfer basis", "transfer bases").c_str());
  }
  return Status::Ok();
}

}  // namespace

Command BackupCommand(CLI::App& app) {
  struct Args {
    std::string output;
    bool force = false;
  };
  auto args = std::make_shared<Args>();
  Command c;
  c.app = app.add_subcommand(
      "backup",
      "the server writes a consistent copy of its store (one committed version, while it serves) "
      "to FILE on the server's host; serve it with trajlib-server --store FILE");
  c.app
      ->add_option("-o,--output", args->output,
                   "absolute path on the server's host; its folder must exist and be writable "
                   "by the server")
      ->required();
  c.app->add_flag("--force", args->force, "replace FILE if it exists");
  c.prepare = [args] {
    if (!std::filesystem::path(args->output).is_absolute()) {
      return Status::InvalidArgument("-o '" + args->output +
                                     "' is not absolute: the server writes it on its own host");
    }
    return Status::Ok();
  };
  c.run = [args](client::Client& client, bool as_json) -> Status {
    client::Progress& progress = client::Progress::OnStderr();
    progress.Tick("the server is writing " + args->output);
    StatusOr<records::BackupReport> report = client.Backup(args->output, args->force);
    progress.EndTick();
    TRAJLIB_RETURN_IF_ERROR(report.status());
    PrintBackup(*report, as_json);
    return Status::Ok();
  };
  return c;
}

Command VerifyCommand(CLI::App& app) {
  struct Args {
    std::string store;
  };
  auto args = std::make_shared<Args>();
  Command c;
  c.app = app.add_subcommand(
      "verify",
      "check every stored record's checksum (the server's store, or --store FILE without a "
      "server); exit 1 naming each damaged record by library and trajectory");
  c.app->add_option("--store", args->store,
                    "a store file (a backup, say) or a PostgreSQL URL to check here, read-only, "
                    "without a server");
  c.run_local = [args](bool as_json) -> std::optional<Status> {
    if (args->store.empty()) return std::nullopt;
    StatusOr<std::unique_ptr<storage::Store>> store = Status::Internal("no store");
    if (storage::IsPostgresUrl(args->store)) {
      storage::PostgresOptions options;
      options.read_only = true;
      store = storage::OpenPostgresStore(args->store, options);
    } else {
      storage::SqliteOptions options;
      options.read_only = true;
      options.create_if_missing = false;
      store = storage::OpenSqliteStore(args->store, options);
    }
    if (!store.ok()) return store.status();
    StatusOr<records::VerifyReport> report = (*store)->Verify();
    if (!report.ok()) return report.status();
    return PrintVerify(*report, as_json);
  };
  c.run = [](client::Client& client, bool as_json) -> Status {
    client::Progress& progress = client::Progress::OnStderr();
    progress.Tick("the server is checking its store");
    StatusOr<records::VerifyReport> report = client.Verify();
    progress.EndTick();
    TRAJLIB_RETURN_IF_ERROR(report.status());
    return PrintVerify(*report, as_json);
  };
  return c;
}

}  // namespace trajlib::cli
