// How every trajlib program reports its result and its errors: under --json exactly one JSON
// document on stdout (the result, or {"error": {"code", "message"}}); every error also as the one
// line "<program>: CODE: message" on stderr; 64-bit ids and seeds in JSON as decimal strings.
// Header-only (nlohmann-json is); the programs include it, the client library does not.
#pragma once

#include <cstdint>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "idl/segment_id.h"
#include "idl/status.h"

namespace trajlib::client {

/// `text` with every control character (line breaks, tabs) as a space: an error is one line,
/// and scripts read the first line of stderr as the reason.
inline std::string OneLine(std::string text) {
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  }
  return text;
}

/// A 64-bit id or seed in JSON: its decimal digits as a string ("10451216379200822465").
/// JSON numbers above 2^53 lose digits in JavaScript and most JSON tools; small counts (steps,
/// versions, pairs) stay numbers.
inline nlohmann::json IdJson(uint64_t id) { return std::to_string(id); }

/// Ids as an array of IdJson strings, in their order.
inline nlohmann::json IdsJson(const std::vector<uint64_t>& ids) {
  nlohmann::json list = nlohmann::json::array();
  for (uint64_t id : ids) list.push_back(IdJson(id));
  return list;
}

/// A segment id (idl/segment_id.h) as {"id": "<decimal>", "trajectory": T, "step": S}: the id
/// a robot reports feedback with, and what it names (trajectory id, index of the pair in it).
inline nlohmann::json SegmentJson(uint64_t segment) {
  return nlohmann::json{{"id", IdJson(segment)},
                        {"trajectory", SegmentTrajectory(segment)},
                        {"step", SegmentIndex(segment)}};
}

/// {"error": {"code": "NOT_FOUND", "message": "..."}}: the document of a failed --json run.
/// `code` is StatusCodeName's name; `message` the status's message on one line.
inline nlohmann::json ErrorJson(const Status& s) {
  return nlohmann::json{
      {"error",
       {{"code", std::string(StatusCodeName(s.code()))}, {"message", OneLine(s.message())}}}};
}

/// Prints `doc` and a line break on stdout and flushes it: the one document of a --json run.
/// `indent` as nlohmann's dump (-1: one line). Invalid UTF-8 in strings (a file name, say) is
/// printed as U+FFFD rather than failing.
inline void PrintJson(const nlohmann::json& doc, int indent = -1) {
  std::cout << doc.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  std::cout.flush();
}

/// Called by ReportError before it writes its line, when set: Progress (progress.h) sets it to
/// erase its line from the terminal, so that programs without a progress line need not link it.
/// Set once, before any thread reports an error.
inline void (*before_error_line)() = nullptr;

/// Reports a failed run and returns 1, its exit status: the line "<program>: CODE: message" on
/// stderr (message on one line; a progress line on the terminal is erased first), and with
/// `as_json` also ErrorJson(s) on stdout. `s` is not ok (an ok status is reported as INTERNAL).
inline int ReportError(std::string_view program, const Status& s, bool as_json) {
  const Status error = s.ok() ? Status::Internal("an error without a status") : s;
  if (before_error_line != nullptr) before_error_line();
  std::fprintf(stderr, "%.*s: %s\n", static_cast<int>(program.size()), program.data(),
               OneLine(error.ToString()).c_str());
  if (as_json) PrintJson(ErrorJson(error));
  return 1;
}

/// True when `argv` holds the word --json before a "--" (which ends the options): how an error
/// found while the command line is parsed, before the --json flag is read, is reported.
inline bool JsonRequested(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--") return false;
    if (a == "--json") return true;
  }
  return false;
}

}  // namespace trajlib::client
