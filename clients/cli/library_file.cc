// Reading and writing library files for `trajlib import` / `export`.
#include "clients/cli/library_file.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace trajlib::cli {
namespace {

constexpr const char* kMazeHeader = "trajectory,x,y,dx,dy,fx,fy";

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

}  // namespace

StatusOr<records::LibraryFile> ParseMazeCsv(std::istream& in) {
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
  while (std::getline(in, line)) {
    ++line_no;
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
    const std::vector<std::string> f = Split(line);
    if (f.size() != 7) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": expected 7 fields, found " + std::to_string(f.size()));
    }
    if (f[0].empty()) {
      return Status::InvalidArgument("line " + std::to_string(line_no) +
                                     ": empty trajectory label");
    }
    double v[6];
    for (int i = 0; i < 6; ++i) {
      const std::string& s = f[i + 1];
      const char* end = s.data() + s.size();
      auto [ptr, ec] = std::from_chars(s.data(), end, v[i]);
      if (ec != std::errc() || ptr != end) {
        return Status::InvalidArgument("line " + std::to_string(line_no) + ": " + kColumns[i + 1] +
                                       " '" + s + "' is not a number");
      }
      if (!std::isfinite(v[i])) {
        return Status::InvalidArgument("line " + std::to_string(line_no) + ": " + kColumns[i + 1] +
                                       " is not finite");
      }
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
      t->set_note("csv trajectory " + current);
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
  return file;
}

StatusOr<records::LibraryFile> ReadLibraryFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound("cannot open '" + path + "'");
  std::string first;
  std::getline(in, first);
  const bool csv = (path.size() > 4 && path.compare(path.size() - 4, 4, ".csv") == 0) ||
                   first.rfind("trajectory,", 0) == 0;
  in.clear();
  in.seekg(0);
  if (csv) {
    auto parsed = ParseMazeCsv(in);
    if (!parsed.ok()) return parsed.status().WithContext(path);
    return parsed;
  }
  records::LibraryFile file;
  if (!file.ParseFromIstream(&in)) {
    return Status::InvalidArgument(path +
                                   ": not a trajlib library file (protobuf "
                                   "records.LibraryFile) nor a maze CSV");
  }
  return file;
}

Status WriteLibraryFile(const records::LibraryFile& file, const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !file.SerializeToOstream(&out)) return Status::Io("cannot write '" + path + "'");
  out.close();
  if (!out) return Status::Io("cannot write '" + path + "'");
  return Status::Ok();
}

}  // namespace trajlib::cli
