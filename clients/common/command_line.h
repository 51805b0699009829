// What every trajlib command-line program shares: one-line parse errors (and their JSON
// document under --json, json_output.h), checks of numbers and of output paths.
// Header-only (CLI11 is); the programs include it, the client library does not.
#pragma once

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "clients/common/json_output.h"

namespace trajlib::client {

/// A CLI11 check that a number option (or each number of a list option) is finite. CLI11's own
/// range checks let NaN through (every comparison with NaN is false).
inline CLI::Validator FiniteNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        try {
          size_t used = 0;
          const double v = std::stod(text, &used);
          if (used == text.size() && std::isfinite(v)) return {};
        } catch (const std::exception&) {
        }
        return "'" + text + "' is not a finite number";
      },
      "FINITE");
}

/// Empty when a file can be written at `path` (its directory exists and is writable, and `path`
/// is not a directory itself); otherwise "<flag>: cannot write into '<dir>'" or "<flag>: '<path>'
/// is a directory". For output files of a run, checked before the run so that its work (and what
/// it changed on the server) is not lost at the end.
inline std::string UnwritableOutput(const std::string& path, const std::string& flag) {
  std::error_code ec;
  if (!path.empty() && std::filesystem::is_directory(path, ec)) {
    return flag + ": '" + path + "' is a directory, not a file";
  }
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  if (std::filesystem::is_directory(dir, ec) && ::access(dir.c_str(), W_OK) == 0) return {};
  return flag + ": cannot write into '" + dir.string() + "'";
}

/// The end of every client program's --help, as a man page ends: the environment, the files of
/// the Debian package and where to read on.
inline constexpr const char* kProgramFooter =
    "ENVIRONMENT\n"
    "  CYCLONEDDS_URI         the Cyclone DDS profile (file://PATH) unless --config names one;\n"
    "                         the package installs /etc/trajlib/loopback.xml (one host),\n"
    "                         lan.xml (a robot LAN) and secure.xml (a LAN with --security)\n"
    "  TRAJLIB_DDS_INTERFACE  the network interface of lan.xml and secure.xml (default eth0)\n"
    "FILES\n"
    "  /usr/share/trajlib/mazes/      maze board layouts (--maze)\n"
    "  /usr/share/trajlib/dog-demos/  LittleDog joystick scripts (trajlib-dog demo --script)\n"
    "  /usr/share/trajlib/make-certs  mints the security folders --security takes\n"
    "SEE ALSO\n"
    "  trajlib, trajlib-server, trajlib-maze, trajlib-dog (each with --help);\n"
    "  /usr/share/doc/trajlib/README.md";

/// Parses the command line. Returns the exit status when the program should end now: 0 after
/// --help, 1 after a usage error, reported as one line "<program>: INVALID_ARGUMENT: ..." on
/// stderr like every other error of the programs (CLI11 alone prints two lines and exits with
/// codes above 100), and with --json anywhere on the command line also as the error document
/// on stdout (ReportError). A first word that names none of the app's subcommands is reported
/// as an unknown command. The usage line of --help names `program` (not the path it was started
/// by), and an app without a footer gets kProgramFooter. std::nullopt: go on.
inline std::optional<int> ParseCommandLine(CLI::App& app, int argc, char** argv,
                                           const char* program) {
  app.name(program);
  if (app.get_footer().empty()) app.footer(kProgramFooter);
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    const std::vector<CLI::App*> commands = app.get_subcommands({});
    if (!commands.empty()) {
      std::string word;  // the first word that is neither an option nor an option's value
      for (int i = 1; i < argc && word.empty(); ++i) {
        const std::string a = argv[i];
        if (a.size() > 1 && a[0] == '-' && a.find('=') == std::string::npos) {
          const CLI::Option* o = app.get_option_no_throw(a);
          if (o != nullptr && o->get_items_expected_min() > 0) ++i;  // skip its value
          continue;
        }
        if (!a.empty() && a[0] != '-') word = a;
      }
      bool known = false;
      std::string names;
      for (const CLI::App* c : commands) {
        known = known || c->get_name() == word;
        names += (names.empty() ? "" : ", ") + c->get_name();
      }
      if (!word.empty() && !known) {
        what = "unknown command '" + word + "' (" + names + "; see --help)";
      }
    }
    return ReportError(program, Status::InvalidArgument(what), JsonRequested(argc, argv));
  }
}

}  // namespace trajlib::client
