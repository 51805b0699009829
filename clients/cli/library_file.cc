// Reading and writing library files for `trajlib import` / `export`.
#include "clients/cli/library_file.h"

#include <google/protobuf/stubs/logging.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <vector>

#include "idl/parse_number.h"

namespace trajlib::cli {
namespace {

constexpr const char* kMazeHeader = "trajectory,x,y,dx,dy,fx,fy";

// What protobuf said while parsing a file: it logs why a parse failed (a string field that is
// not UTF-8, say) to stderr, where it would be a second line beside the command's one.
std::string protobuf_said;

void KeepProtobufMessage(google::protobuf::LogLevel, const char*, int, const std::string& message) {
  if (protobuf_said.empty()) protobuf_said = message;
}

/// Parses `in` as a LibraryFile with protobuf's log kept in *why instead of on stderr.
bool ParseLibraryFile(std::istream& in, records::LibraryFile* file, std::string* why) {
  protobuf_said.clear();
  google::protobuf::LogHandler* before = google::protobuf::SetLogHandler(&KeepProtobufMessage);
  const bool ok = file->ParseFromIstream(&in);
  google::protobuf::SetLogHandler(before);
  *why = protobuf_said;
  // "... when parsing a protocol buffer. Use the 'bytes' type ...": the first sentence says it.
  if (const size_t cut = why->find(" when parsing"); cut != std::string::npos) why->resize(cut);
  return ok;
}

std::string Trim(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
  size_t i = 0;
  while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
  return s.substr(i);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream ss(line);
  while (std::getline(ss, field, ',')) fields.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

/// The comment that carries a trajectory's note in the maze CSV: "# note: TEXT" right before the
/// trajectory's first row (older readers skip it as a comment).
constexpr std::string_view kNotePrefix = "# note:";
constexpr size_t kMaxNoteBytes = 1024;  // storage/store.h's bound
constexpr size_t kMaxLabelBytes = 128;  // storage/store.h's bound

/// A note as one comment line: backslash, line breaks and tabs escaped (\\, \n, \r, \t).
std::string EscapeNote(std::string_view note) {
  std::string out;
  for (char c : note) {
    switch (c) {
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        out += c;
    }
  }
  return out;
}

/// EscapeNote undone; a backslash before any other character stays as written.
std::string UnescapeNote(std::string_view text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    const char next = i + 1 < text.size() ? text[i + 1] : '\0';
    if (text[i] == '\\' && (next == '\\' || next == 'n' || next == 'r' || next == 't')) {
      out += next == 'n' ? '\n' : next == 'r' ? '\r' : next == 't' ? '\t' : '\\';
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

/// Whether `label` reads back from a CSV row as itself: not empty, no comma, quote or control
/// character, no space at either end, not a comment.
bool IsCsvLabel(std::string_view label) {
  if (label.empty() || label.size() > kMaxLabelBytes || label.front() == '#') return false;
  if (label.front() == ' ' || label.back() == ' ') return false;
  for (char c : label) {
    if (c == ',' || c == '"' || static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
  }
  return true;
}

// Length of the valid UTF-8 sequence at s[i], or 0 when none starts there.
size_t Utf8SequenceLength(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  size_t n = 0;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) n = 2;
  if (c >= 0xE0 && c <= 0xEF) n = 3;
  if (c >= 0xF0 && c <= 0xF4) n = 4;
  if (n == 0 || i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xC0) != 0x80) return 0;
  }
  // Overlong forms, surrogates and code points past U+10FFFF.
  if (c == 0xE0 && b(i + 1) < 0xA0) return 0;
  if (c == 0xED && b(i + 1) > 0x9F) return 0;
  if (c == 0xF0 && b(i + 1) < 0x90) return 0;
  if (c == 0xF4 && b(i + 1) > 0x8F) return 0;
  return n;
}

}  // namespace

StatusOr<double> ParseNumber(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  return ParseFiniteNumber(text);
}

bool IsValidUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const size_t n = Utf8SequenceLength(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

std::string SanitizedUtf8(std::string_view s, size_t max_bytes) {
  std::string out;
  for (size_t i = 0; i < s.size();) {
    const size_t n = Utf8SequenceLength(s, i);
    const std::string_view piece = n == 0 ? std::string_view("?") : s.substr(i, n);
    if (out.size() + piece.size() > max_bytes) break;
    out.append(piece);
    i += n == 0 ? 1 : n;
  }
  return out;
}

StatusOr<records::LibraryFile> ParseMazeCsv(std::istream& in, std::string_view source) {
  static const char* kColumns[] = {"trajectory", "x", "y", "dx", "dy", "fx", "fy"};
  records::LibraryFile file;
  records::Library* lib = file.mutable_library();
  lib->set_robot(records::ROBOT_MAZE);
  lib->set_kind("trajectory");
  lib->set_state_dim(4);
  lib->set_action_dim(2);
  std::string line;
  size_t line_no = 0;
  bool header = false;
  std::string current;
  std::set<std::string> finished;
  records::Trajectory* t = nullptr;
  std::optional<std::string> note;  // of the next trajectory, from "# note:" lines
  size_t note_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // a UTF-8 BOM
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line.compare(first, kNotePrefix.size(), kNotePrefix) == 0) {
      // Not trimmed further: a note keeps its spaces. Several lines make one note, line by line.
      std::string_view text = std::string_view(line).substr(first + kNotePrefix.size());
      if (!text.empty() && text.front() == ' ') text.remove_prefix(1);
      note = note.has_value() ? *note + "\n" + UnescapeNote(text) : UnescapeNote(text);
      note_line = line_no;
      if (!IsValidUtf8(*note)) {
        return Status::InvalidArgument("line " + std::to_string(line_no) +
                                       ": the note is not valid UTF-8");
      }
      if (note->size() > kMaxNoteBytes) {
        return Status::InvalidArgument("line " + std::to_string(line_no) + ": the note has " +
                                       std::to_string(note->size()) + " bytes; at most " +
                                       std::to_string(kMaxNoteBytes));
      }
      continue;
    }
    line = Trim(line);
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      std::string compact;
      for (char c : line) {
        if (c != ' ') compact += c;
      }
      if (compact != kMazeHeader) {
        return Status::InvalidArgument("line " + std::to_string(line_no) +
                                       ": the header must be '" + kMazeHeader + "'");
      }
      header = true;
      continue;
    }
    if (line.find('"') != std::string::npos) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": quoted fields are not supported (plain comma-separated "
                                     "labels and numbers only)");
    }
    const std::vector<std::string> f = Split(line);
    if (f.size() != 7) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": expected 7 fields, found " + std::to_string(f.size()));
    }
    if (f[0].empty()) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": empty trajectory label");
    }
    if (!IsValidUtf8(f[0])) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": the trajectory label is not valid UTF-8");
    }
    double v[6];
    for (int i = 0; i < 6; ++i) {
      StatusOr<double> number = ParseNumber(f[i + 1]);
      if (!number.ok()) {
        return Status::InvalidArgument("line " + std::to_string(line_no) + ": " + kColumns[i + 1] +
                                       " " + number.status().message());
      }
      v[i] = *number;
    }
    if (f[0].size() > kMaxLabelBytes) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": the trajectory label has " + std::to_string(f[0].size()) +
                                     " bytes; at most " + std::to_string(kMaxLabelBytes));
    }
    if (t != nullptr && f[0] == current && note.has_value()) {
      return Status::InvalidArgument("line " + std::to_string(note_line) +
                                     ": a '# note:' line belongs right before a trajectory's "
                                     "first row, not inside trajectory '" +
                                     current + "'");
    }
    if (t == nullptr || f[0] != current) {
      if (t != nullptr) finished.insert(current);
      if (finished.count(f[0]) != 0) {
        return Status::InvalidArgument("line " + std::to_string(line_no) + ": trajectory '" + f[0] +
                                       "' continues after another trajectory began");
      }
      current = f[0];
      t = file.add_trajectories();
      t->set_id(static_cast<uint64_t>(file.trajectories_size()));
      t->set_origin(records::ORIGIN_IMPORT);
      t->set_state_dim(4);
      t->set_action_dim(2);
      t->set_label(current);
      if (note.has_value()) {
        t->set_note(*note);
        note.reset();
      } else {
        std::string from = source.empty() ? std::string("csv") : std::string(source) + ",";
        t->set_note(SanitizedUtf8(from.append(" trajectory ").append(current), kMaxNoteBytes));
      }
    }
    for (int i = 0; i < 4; ++i) t->add_states(v[i]);
    for (int i = 4; i < 6; ++i) t->add_actions(v[i]);
  }
  if (!header)
    return Status::InvalidArgument("line 1: the file is empty; expected the header '" +
                                   std::string(kMazeHeader) + "'");
  if (file.trajectories_size() == 0) {
    return Status::InvalidArgument("line " + std::to_string(line_no) + ": no state/action rows");
  }
  if (note.has_value()) {
    return Status::InvalidArgument("line " + std::to_string(note_line) +
                                   ": a '# note:' line with no trajectory after it");
  }
  return file;
}

StatusOr<records::LibraryFile> ReadLibraryFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return Status::InvalidArgument("'" + path + "' is a directory, not a library file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    if (err == ENOENT) return Status::NotFound("cannot open '" + path + "': no such file");
    return Status::Io("cannot open '" + path + "': " + std::strerror(err));
  }
  if (in.peek() == std::ifstream::traits_type::eof()) {
    return Status::InvalidArgument(path + ": the file is empty");
  }
  std::string first;
  std::getline(in, first);
  if (first.rfind("\xEF\xBB\xBF", 0) == 0) first.erase(0, 3);
  const bool csv = (path.size() > 4 && path.compare(path.size() - 4, 4, ".csv") == 0) ||
                   first.rfind("trajectory,", 0) == 0;
  in.clear();
  in.seekg(0);
  if (csv) {
    auto parsed = ParseMazeCsv(in, std::filesystem::path(path).filename().string());
    if (!parsed.ok()) return parsed.status().WithContext(path);
    return parsed;
  }
  records::LibraryFile file;
  std::string why;
  if (!ParseLibraryFile(in, &file, &why)) {
    std::string message = path + ": not a trajlib library file (protobuf records.LibraryFile";
    if (!why.empty()) message.append(": ").append(why);
    message.append(") nor a maze CSV");
    return Status::InvalidArgument(message);
  }
  if (!file.has_library()) {
    return Status::InvalidArgument(path + ": holds no library record (not a trajlib library file)");
  }
  if (file.library().has_file_trajectories() &&
      file.library().file_trajectories() != static_cast<uint64_t>(file.trajectories_size())) {
    return Status::InvalidArgument(
        path + ": the file was cut short: it holds " + std::to_string(file.trajectories_size()) +
        " of its " + std::to_string(file.library().file_trajectories()) + " trajectories");
  }
  return file;
}

Status WriteMazeCsv(const records::LibraryFile& file, std::ostream& out) {
  if (file.library().robot() != records::ROBOT_MAZE) {
    return Status::InvalidArgument(
        "a CSV file holds a maze library; write this library to a protobuf file (e.g. .pb)");
  }
  out << kMazeHeader << "\n";
  // The shortest form that reads back to the same double (std::to_chars without a precision).
  char number[32];
  auto put = [&](double v) {
    const auto [end, ec] = std::to_chars(number, number + sizeof number, v);
    out << ',' << std::string_view(number, ec == std::errc() ? end - number : 0);
  };
  std::set<std::string> used;  // labels written so far: each names one trajectory
  for (const records::Trajectory& t : file.trajectories()) {
    if (t.state_dim() != 4 || t.action_dim() != 2) {
      return Status::InvalidArgument("trajectory " + std::to_string(t.id()) +
                                     " is not a maze trajectory (4 state and 2 action numbers)");
    }
    // Its own label when that reads back as itself and is not taken, else "t<id>".
    std::string label = t.label();
    if (!IsCsvLabel(label) || used.count(label) != 0) {
      std::string by_id(1, 't');  // (not "t" + ...: GCC 12 warns falsely, -Wrestrict)
      by_id.append(std::to_string(t.id()));
      label = by_id;
      for (int k = 2; used.count(label) != 0; ++k) {
        label = by_id;
        label.append("-").append(std::to_string(k));
      }
    }
    used.insert(label);
    if (!t.note().empty()) out << kNotePrefix << ' ' << EscapeNote(t.note()) << '\n';
    for (int i = 0; 4 * i + 3 < t.states_size() && 2 * i + 1 < t.actions_size(); ++i) {
      out << label;
      for (int k = 0; k < 4; ++k) put(t.states(4 * i + k));
      for (int k = 0; k < 2; ++k) put(t.actions(2 * i + k));
      out << '\n';
    }
  }
  return Status::Ok();
}

Status WriteLibraryFile(const records::LibraryFile& file, const std::string& path) {
  const bool csv = path.size() > 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  if (csv && file.library().robot() != records::ROBOT_MAZE) {
    return Status::InvalidArgument(
        "a CSV file holds a maze library; write this library to a protobuf file (e.g. .pb)");
  }
  // Written beside the target and renamed over it: a failed or interrupted export leaves any
  // earlier file whole.
  const std::string temporary = path + ".tmp-" + std::to_string(::getpid());
  Status written = Status::Ok();
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Io("cannot write '" + path + "': " + std::strerror(errno));
    if (csv) {
      written = WriteMazeCsv(file, out);
    } else {
      records::LibraryFile counted = file;
      counted.mutable_library()->set_file_trajectories(
          static_cast<uint64_t>(file.trajectories_size()));
      if (!counted.SerializeToOstream(&out)) written = Status::Io("cannot write '" + path + "'");
    }
    out.close();
    if (written.ok() && !out) written = Status::Io("cannot write '" + path + "'");
  }
  if (written.ok() && std::rename(temporary.c_str(), path.c_str()) != 0) {
    written = Status::Io("cannot write '" + path + "': " + std::strerror(errno));
  }
  if (!written.ok()) std::remove(temporary.c_str());
  return written;
}

}  // namespace trajlib::cli
