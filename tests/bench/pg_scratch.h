// PostgreSQL for the store's tests, benchmarks and experiments: a throw-away
// cluster of deploy/pg-scratch, and a schema of its own in a database that a store URL points
// into (each test or run its own, so that they share one database without seeing each other).
#pragma once

#include <stdlib.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <pqxx/pqxx>
#include <string>
#include <utility>

namespace trajlib::scratch {

/// The store URL of schema `schema` in the database of `base`: `base` with its search_path set.
inline std::string SchemaUrl(const std::string& base, const std::string& schema) {
  return base + (base.find('?') == std::string::npos ? "?" : "&") + "options=-csearch_path%3D" +
         schema;
}

/// deploy/pg-scratch as a program in build/bin sees it.
inline std::string PgScratchScript() {
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / ".." / ".." / "deploy" /
          "pg-scratch")
      .lexically_normal()
      .string();
}

/// A throw-away cluster started by deploy/pg-scratch in a folder of its own under /tmp (made by
/// mkdtemp: pg-scratch hands it to the postgres user when run as root), stopped and deleted on
/// destruction. url() is empty when it did not start.
class ScratchCluster {
 public:
  explicit ScratchCluster(const std::string& prefix, std::string script = PgScratchScript())
      : script_(std::move(script)) {
    std::string pattern = "/tmp/" + prefix + "-pg-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) return;
    folder_ = pattern;
    const std::string cmd = script_ + " start " + folder_;
    FILE* p = ::popen(cmd.c_str(), "r");
    if (p == nullptr) return;
    std::array<char, 512> line{};
    if (std::fgets(line.data(), line.size(), p) != nullptr) url_ = line.data();
    ::pclose(p);
    while (!url_.empty() && (url_.back() == '\n' || url_.back() == ' ')) url_.pop_back();
  }
  ~ScratchCluster() {
    if (folder_.empty()) return;
    const std::string cmd = script_ + " stop " + folder_ + " >/dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "%s failed\n", cmd.c_str());
  }
  ScratchCluster(const ScratchCluster&) = delete;
  ScratchCluster& operator=(const ScratchCluster&) = delete;

  const std::string& url() const { return url_; }
  const std::string& script() const { return script_; }

 private:
  std::string script_;
  std::string folder_;
  std::string url_;
};

/// Schema `name` in the database of `base`, made now (after dropping one of that name) and
/// dropped with everything in it on destruction. url() is the store URL into it
/// (SchemaUrl); when it could not be made, url() is empty and error() says why.
class ScratchSchema {
 public:
  ScratchSchema(std::string base, std::string name)
      : base_(std::move(base)), name_(std::move(name)) {
    try {
      pqxx::connection admin(base_);
      pqxx::nontransaction w(admin);
      w.exec("DROP SCHEMA IF EXISTS " + name_ + " CASCADE");
      w.exec("CREATE SCHEMA " + name_);
      url_ = SchemaUrl(base_, name_);
    } catch (const std::exception& e) {
      error_ = "cannot make schema " + name_ + " on " + base_ + ": " + e.what();
    }
  }
  ~ScratchSchema() {
    if (url_.empty()) return;
    try {
      pqxx::connection admin(base_);
      pqxx::nontransaction(admin).exec("DROP SCHEMA IF EXISTS " + name_ + " CASCADE");
    } catch (const std::exception&) {
    }
  }
  ScratchSchema(const ScratchSchema&) = delete;
  ScratchSchema& operator=(const ScratchSchema&) = delete;

  const std::string& url() const { return url_; }
  const std::string& name() const { return name_; }
  const std::string& error() const { return error_; }

 private:
  std::string base_;
  std::string name_;
  std::string url_;
  std::string error_;
};

}  // namespace trajlib::scratch
