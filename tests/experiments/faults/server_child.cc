// A trajlib-server child process for the fault experiments (see server_child.h).
#include "tests/experiments/faults/server_child.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <thread>

#include "storage/sqlite_check.h"

extern char** environ;

namespace trajlib::faults {

ServerChild::~ServerChild() {
  if (pid_ > 0) Kill();
}

Status ServerChild::Spawn(uint64_t file_size_limit) {
  if (pid_ > 0) return Status::FailedPrecondition("the server runs already");
  const std::string exe =
      std::filesystem::read_symlink("/proc/self/exe").parent_path() / "trajlib-server";
  std::vector<std::string> args = {
      exe, "--store", store_, "--domain", std::to_string(domain_), "--exit-with-parent"};
  args.insert(args.end(), extra_.begin(), extra_.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  // An ignored signal stays ignored across exec: a write past RLIMIT_FSIZE then fails with
  // EFBIG, as a full disk fails with ENOSPC, instead of killing the server.
  struct sigaction old_xfsz {};
  if (file_size_limit > 0) {
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigaction(SIGXFSZ, &ignore, &old_xfsz);
  }
  const int rc = posix_spawn(&pid_, exe.c_str(), &fa, nullptr, argv.data(), environ);
  if (file_size_limit > 0) sigaction(SIGXFSZ, &old_xfsz, nullptr);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    pid_ = -1;
    return Status::Unavailable("cannot start " + exe);
  }
  if (file_size_limit > 0) {
    // Set before the server has written anything large: it opens the store first, and the
    // experiment's large writes come with its requests.
    const struct rlimit limit = {file_size_limit, file_size_limit};
    if (prlimit(pid_, RLIMIT_FSIZE, &limit, nullptr) != 0) {
      Kill();
      return Status::Unavailable("prlimit(RLIMIT_FSIZE) on the server failed");
    }
  }
  return Status::Ok();
}

StatusOr<std::chrono::duration<double>> ServerChild::Start(std::chrono::seconds within,
                                                           uint64_t file_size_limit) {
  const auto t0 = std::chrono::steady_clock::now();
  TRAJLIB_RETURN_IF_ERROR(Spawn(file_size_limit));
  client::ClientOptions options;
  options.domain = domain_;
  options.connect_timeout = std::chrono::milliseconds(250);
  options.call_timeout = std::chrono::milliseconds(500);
  TRAJLIB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> probe, client::Client::Connect(options));
  for (;;) {
    if (!running()) return Status::Unavailable("trajlib-server exited at start; see " + log_);
    auto status = probe->GetStatus();
    const auto now = std::chrono::steady_clock::now();
    if (status.ok()) return std::chrono::duration<double>(now - t0);
    if (now - t0 > within) {
      return Status::Unavailable("trajlib-server did not answer within " +
                                 std::to_string(within.count()) + " s; see " + log_);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

int ServerChild::Wait() {
  if (pid_ <= 0) return -1;
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void ServerChild::Kill() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  (void)Wait();
}

int ServerChild::Terminate() {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  return Wait();
}

bool ServerChild::running() const { return pid_ > 0 && waitpid(pid_, nullptr, WNOHANG) == 0; }

StatusOr<std::unique_ptr<client::Client>> ServerChild::Connect(
    client::ClientOptions options) const {
  options.domain = domain_;
  return client::Client::Connect(options);
}

StatusOr<std::unique_ptr<client::Client>> ServerChild::Connect(
    std::chrono::nanoseconds call_timeout) const {
  client::ClientOptions options;
  options.call_timeout = call_timeout;
  options.grow_timeout = call_timeout;
  options.connect_timeout = std::chrono::seconds(10);
  return Connect(options);
}

StatusOr<StoreCheck> CheckStoreFile(const std::string& path) {
  StoreCheck check;
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    return Status::Io("cannot open '" + path + "': " + why);
  }
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &stmt, nullptr) == SQLITE_OK &&
      sqlite3_step(stmt) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(stmt, 0);
    check.integrity = text ? reinterpret_cast<const char*>(text) : "";
    check.integrity_ok = check.integrity == "ok";
  } else {
    check.integrity = sqlite3_errmsg(db);
  }
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  TRAJLIB_ASSIGN_OR_RETURN(const records::VerifyReport report, storage::VerifySqliteFile(path));
  check.damaged = static_cast<uint64_t>(report.damage_size());
  check.libraries = report.libraries();
  check.trajectories = report.trajectories();
  return check;
}

}  // namespace trajlib::faults
