// Demonstration recordings as CSV files (see recording_csv.h).
#include "drivers/dog/recording_csv.h"

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "drivers/dog/recording_check.h"
#include "idl/parse_number.h"

namespace trajlib::dog {
namespace {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const std::size_t comma = line.find(',');
    fields.push_back(Trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) break;
    line.remove_prefix(comma + 1);
  }
  return fields;
}

// True when `s` is well-formed UTF-8 (no overlong forms, surrogates or code points past
// U+10FFFF): what a protobuf string field may hold.
bool IsUtf8(std::string_view s) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = b(i);
    std::size_t n = 0;
    if (c < 0x80) n = 1;
    if (c >= 0xC2 && c <= 0xDF) n = 2;
    if (c >= 0xE0 && c <= 0xEF) n = 3;
    if (c >= 0xF0 && c <= 0xF4) n = 4;
    if (n == 0 || i + n > s.size()) return false;
    for (std::size_t k = 1; k < n; ++k) {
      if ((b(i + k) & 0xC0) != 0x80) return false;
    }
    if (n > 1) {
      if (c == 0xE0 && b(i + 1) < 0xA0) return false;
      if (c == 0xED && b(i + 1) > 0x9F) return false;
      if (c == 0xF0 && b(i + 1) < 0x90) return false;
      if (c == 0xF4 && b(i + 1) > 0x8F) return false;
    }
    i += n;
  }
  return true;
}

// The number in `text` (the whole field), or an error naming the column.
StatusOr<double> ParseNumber(std::string_view text, int column) {
  StatusOr<double> v = ParseFiniteNumber(text);
  if (!v.ok())
    return Status::InvalidArgument(RecordingColumnName(column) + " " + v.status().message());
  return v;
}

StatusOr<RecordingRow> ParseRow(const std::vector<std::string_view>& fields) {
  double n[8 + kNumJoints];
  for (int c = 0; c < 8 + kNumJoints; ++c) {
    TRAJLIB_ASSIGN_OR_RETURN(n[c], ParseNumber(fields[c], c));
  }
  RecordingRow row;
  row.t = n[0];
  row.trunk_position = Eigen::Vector3d(n[1], n[2], n[3]);
  row.trunk_orientation = Eigen::Quaterniond(n[4], n[5], n[6], n[7]);  // w, x, y, z
  for (int j = 0; j < kNumJoints; ++j) row.q[j] = n[8 + j];
  for (int leg = 0; leg < kNumLegs; ++leg) {
    const int c = 8 + kNumJoints + leg;
    if (fields[c] != "0" && fields[c] != "1") {
      return Status::InvalidArgument(RecordingColumnName(c) + " '" + std::string(fields[c]) +
                                     "' is not 0 or 1");
    }
    row.contact[leg] = fields[c] == "1";
  }
  return row;
}

// `# key: value` of a leading comment line into *recording; *seen_* catch repeats.
Status ParseComment(std::string_view line, Recording* recording, bool* seen_terrain,
                    bool* seen_note) {
  line.remove_prefix(1);  // '#'
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) return Status::Ok();  // a plain comment
  const std::string_view key = Trim(line.substr(0, colon));
  const std::string_view value = Trim(line.substr(colon + 1));
  bool* seen = key == "terrain" ? seen_terrain : key == "note" ? seen_note : nullptr;
  if (seen == nullptr) return Status::Ok();  // another tool's key
  if (*seen) return Status::InvalidArgument("a second '# " + std::string(key) + ":' line");
  if (!IsUtf8(value)) return Status::InvalidArgument("the " + std::string(key) + " is not UTF-8");
  *seen = true;
  (key == "terrain" ? recording->terrain : recording->note) = std::string(value);
  return Status::Ok();
}

Status CheckHeader(const std::vector<std::string_view>& fields) {
  if (fields.size() != static_cast<std::size_t>(kRecordingColumns)) {
    return Status::InvalidArgument("the header has " + std::to_string(fields.size()) +
                                   " columns, want " + std::to_string(kRecordingColumns) +
                                   " (t,x,y,z,qw,qx,qy,qz,FL_roll,...,HR_contact)");
  }
  for (int c = 0; c < kRecordingColumns; ++c) {
    if (fields[c] != RecordingColumnName(c)) {
      return Status::InvalidArgument("header column " + std::to_string(c + 1) + " is '" +
                                     std::string(fields[c]) + "', want '" + RecordingColumnName(c) +
                                     "'");
    }
  }
  return Status::Ok();
}

}  // namespace

StatusOr<Recording> ReadRecordingCsv(std::istream& in, std::string_view source) {
  const std::string src(source);
  const auto at = [&](std::size_t line_no) { return src + ": line " + std::to_string(line_no); };
  Recording recording;
  bool header = false;
  bool seen_terrain = false;
  bool seen_note = false;
  std::string text;
  std::size_t line_no = 0;
  while (std::getline(in, text)) {
    ++line_no;
    const std::string_view line = Trim(text);
    if (line.empty()) continue;
    if (!header) {
      if (line.front() == '#') {
        TRAJLIB_RETURN_IF_ERROR(
            ParseComment(line, &recording, &seen_terrain, &seen_note).WithContext(at(line_no)));
        continue;
      }
      TRAJLIB_RETURN_IF_ERROR(CheckHeader(Split(line)).WithContext(at(line_no)));
      header = true;
      continue;
    }
    const std::vector<std::string_view> fields = Split(line);
    if (fields.size() != static_cast<std::size_t>(kRecordingColumns)) {
      return Status::InvalidArgument(at(line_no) + ": " + std::to_string(fields.size()) +
                                     " fields, want " + std::to_string(kRecordingColumns));
    }
    StatusOr<RecordingRow> row = ParseRow(fields);
    if (!row.ok()) return row.status().WithContext(at(line_no));
    TRAJLIB_RETURN_IF_ERROR(
        CheckRecordingRow(*row, recording.rows.empty() ? nullptr : &recording.rows.back())
            .WithContext(at(line_no)));
    recording.rows.push_back(*row);
  }
  if (in.bad()) return Status::Io(src + ": read failed");
  if (!header) {
    return Status::InvalidArgument(at(line_no + 1) + ": no header (t,x,y,z,qw,...,HR_contact)");
  }
  if (recording.rows.empty()) {
    return Status::InvalidArgument(at(line_no + 1) + ": no rows after the header");
  }
  return recording;
}

Status WriteRecordingCsv(const Recording& recording, std::ostream& out) {
  for (const std::string* s : {&recording.terrain, &recording.note}) {
    if (s->find_first_of("\r\n") != std::string::npos) {
      return Status::InvalidArgument(
          std::string(s == &recording.terrain ? "the terrain" : "the note") +
          " of a recording holds a line break");
    }
  }
  if (!recording.terrain.empty()) out << "# terrain: " << recording.terrain << '\n';
  if (!recording.note.empty()) out << "# note: " << recording.note << '\n';
  for (int c = 0; c < kRecordingColumns; ++c) out << (c ? "," : "") << RecordingColumnName(c);
  out << '\n';
  // The shortest form that reads back to the same double (std::to_chars without a precision).
  char number[32];
  const auto put = [&](double v, bool first = false) {
    const auto [end, ec] = std::to_chars(number, number + sizeof number, v);
    if (!first) out << ',';
    out << std::string_view(number, ec == std::errc() ? end - number : 0);
  };
  for (const RecordingRow& row : recording.rows) {
    put(row.t, true);
    for (int k = 0; k < 3; ++k) put(row.trunk_position[k]);
    put(row.trunk_orientation.w());
    put(row.trunk_orientation.x());
    put(row.trunk_orientation.y());
    put(row.trunk_orientation.z());
    for (int j = 0; j < kNumJoints; ++j) put(row.q[j]);
    for (bool c : row.contact) out << (c ? ",1" : ",0");
    out << '\n';
  }
  if (!out) return Status::Io("writing the recording failed");
  return Status::Ok();
}

}  // namespace trajlib::dog
