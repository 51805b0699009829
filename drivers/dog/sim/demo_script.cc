// The demonstration script's JSON form (see demo_script.h).
#include "drivers/dog/sim/demo_script.h"

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog::sim {
namespace {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;  // for writing: keys in the order given

Status Bad(const std::string& where, std::string_view what) {
  std::string m(where);
  m.append(": ");
  m.append(what);
  return Status::InvalidArgument(std::move(m));
}

std::string Field(const std::string& where, std::string_view name) {
  std::string s(where);
  if (!s.empty()) s.push_back('.');
  s.append(name);
  return s;
}

// Every key of `obj` must be one of `allowed`.
Status OnlyFields(const json& obj, const std::string& where,
                  std::initializer_list<std::string_view> allowed) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (std::string_view a : allowed) known = known || it.key() == a;
    if (!known) return Bad(Field(where, it.key()), "unknown field");
  }
  return Status::Ok();
}

StatusOr<double> Number(const json& obj, const std::string& where, std::string_view name,
                        std::optional<double> fallback = std::nullopt) {
  const auto it = obj.find(name);
  if (it == obj.end()) {
    if (fallback.has_value()) return *fallback;
    return Bad(Field(where, name), "missing");
  }
  if (!it->is_number()) return Bad(Field(where, name), "not a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) return Bad(Field(where, name), "not finite");
  return v;
}

StatusOr<std::string> Text(const json& obj, const std::string& where, std::string_view name,
                           std::optional<std::string> fallback = std::nullopt) {
  const auto it = obj.find(name);
  if (it == obj.end()) {
    if (fallback.has_value()) return *fallback;
    return Bad(Field(where, name), "missing");
  }
  if (!it->is_string()) return Bad(Field(where, name), "not a string");
  return it->get<std::string>();
}

StatusOr<Leg> LegField(const json& obj, const std::string& where, std::string_view name) {
  TRAJLIB_ASSIGN_OR_RETURN(const std::string text, Text(obj, where, name));
  StatusOr<Leg> leg = ParseLegName(text);
  if (!leg.ok()) return Bad(Field(where, name), leg.status().message());
  return leg;
}

StatusOr<double> Duration(const json& obj, const std::string& where) {
  TRAJLIB_ASSIGN_OR_RETURN(const double d, Number(obj, where, "duration"));
  if (!(d > 0)) return Bad(Field(where, "duration"), "must be > 0 s");
  if (d > 3600) return Bad(Field(where, "duration"), "longer than an hour");
  return d;
}

StatusOr<DemoCommand> ParseBody(const json& c, const std::string& where, DemoCommand cmd) {
  TRAJLIB_RETURN_IF_ERROR(
      OnlyFields(c, where, {"cmd", "duration", "dx", "dy", "dz", "droll", "dpitch", "dyaw"}));
  const std::array<std::string_view, 6> names = {"dx", "dy", "dz", "droll", "dpitch", "dyaw"};
  for (int k = 0; k < 6; ++k) {
    TRAJLIB_ASSIGN_OR_RETURN(const double v, Number(c, where, names[k], 0.0));
    (k < 3 ? cmd.translation[k] : cmd.rotation[k - 3]) = v;
  }
  return cmd;
}

StatusOr<DemoCommand> ParseShift(const json& c, const std::string& where, DemoCommand cmd) {
  TRAJLIB_RETURN_IF_ERROR(
      OnlyFields(c, where, {"cmd", "duration", "away", "legs", "margin", "height", "orient"}));
  const bool away = c.contains("away"), legs = c.contains("legs");
  if (away == legs) return Bad(where, "give one of 'away' (a leg) and 'legs' (3 or 4 legs)");
  if (away) {
    TRAJLIB_ASSIGN_OR_RETURN(const Leg leg, LegField(c, where, "away"));
    cmd.support.fill(true);
    cmd.support[leg] = false;
  } else {
    const json& list = c.at("legs");
    const std::string f = Field(where, "legs");
    if (!list.is_array()) return Bad(f, "not an array of legs");
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string at = f + "[" + std::to_string(i) + "]";
      if (!list[i].is_string()) return Bad(at, "not a leg name");
      StatusOr<Leg> leg = ParseLegName(list[i].get<std::string>());
      if (!leg.ok()) return Bad(at, leg.status().message());
      if (cmd.support[*leg]) return Bad(at, "named twice");
      cmd.support[*leg] = true;
    }
    if (list.size() < 3) return Bad(f, "a support polygon needs 3 or 4 legs");
  }
  TRAJLIB_ASSIGN_OR_RETURN(cmd.margin, Number(c, where, "margin", 0.03));
  if (cmd.margin < 0 || cmd.margin > 0.1) return Bad(Field(where, "margin"), "outside 0..0.1 m");
  if (c.contains("height")) {
    TRAJLIB_ASSIGN_OR_RETURN(const double h, Number(c, where, "height"));
    if (!(h > 0.03) || h > 0.3) return Bad(Field(where, "height"), "outside 0.03..0.3 m");
    cmd.shift_height = h;
  }
  if (c.contains("orient")) {
    if (!c.at("orient").is_boolean()) return Bad(Field(where, "orient"), "not true or false");
    cmd.orient = c.at("orient").get<bool>();
  }
  return cmd;
}

StatusOr<DemoCommand> ParseLegCommand(const json& c, const std::string& where, DemoCommand cmd) {
  TRAJLIB_ASSIGN_OR_RETURN(cmd.leg, LegField(c, where, "leg"));
  if (cmd.kind == DemoCommandKind::kLift) {
    TRAJLIB_RETURN_IF_ERROR(OnlyFields(c, where, {"cmd", "duration", "leg", "height"}));
    TRAJLIB_ASSIGN_OR_RETURN(cmd.lift_height, Number(c, where, "height", 0.04));
    if (!(cmd.lift_height > 0) || cmd.lift_height > 0.2) {
      return Bad(Field(where, "height"), "outside (0, 0.2] m");
    }
  } else if (cmd.kind == DemoCommandKind::kFoot) {
    TRAJLIB_RETURN_IF_ERROR(
        OnlyFields(c, where, {"cmd", "duration", "leg", "frame", "x", "y", "z", "dx", "dy", "dz"}));
    TRAJLIB_ASSIGN_OR_RETURN(const std::string frame, Text(c, where, "frame", "terrain"));
    if (frame == "terrain") {
      cmd.frame = FootFrame::kTerrain;
    } else if (frame == "body") {
      cmd.frame = FootFrame::kBody;
    } else {
      return Bad(Field(where, "frame"), "'" + frame + "' is neither 'terrain' nor 'body'");
    }
    TRAJLIB_ASSIGN_OR_RETURN(cmd.point.x(), Number(c, where, "x"));
    TRAJLIB_ASSIGN_OR_RETURN(cmd.point.y(), Number(c, where, "y"));
    std::optional<double> z;
    if (cmd.frame == FootFrame::kTerrain) z = 0.0;  // resting on the terrain
    TRAJLIB_ASSIGN_OR_RETURN(cmd.point.z(), Number(c, where, "z", z));
    const std::array<std::string_view, 3> moves = {"dx", "dy", "dz"};
    for (int k = 0; k < 3; ++k) {
      TRAJLIB_ASSIGN_OR_RETURN(cmd.translation[k], Number(c, where, moves[k], 0.0));
    }
  } else {  // kDown
    TRAJLIB_RETURN_IF_ERROR(OnlyFields(c, where, {"cmd", "duration", "leg", "z"}));
    TRAJLIB_ASSIGN_OR_RETURN(cmd.point.z(), Number(c, where, "z", -kDownPress));
  }
  return cmd;
}

StatusOr<DemoCommand> ParseCommand(const json& with_flag, const std::string& where) {
  if (!with_flag.is_object()) return Bad(where, "not an object");
  DemoCommand cmd;
  // "dynamic" is allowed on every command; the rest is the command's own.
  json c = with_flag;
  if (c.contains("dynamic")) {
    if (!c.at("dynamic").is_boolean()) return Bad(Field(where, "dynamic"), "not true or false");
    cmd.dynamic = c.at("dynamic").get<bool>();
    c.erase("dynamic");
  }
  TRAJLIB_ASSIGN_OR_RETURN(const std::string name, Text(c, where, "cmd"));
  bool known = false;
  for (DemoCommandKind k :
       {DemoCommandKind::kBody, DemoCommandKind::kShift, DemoCommandKind::kLift,
        DemoCommandKind::kFoot, DemoCommandKind::kDown, DemoCommandKind::kWait}) {
    if (name == DemoCommandName(k)) {
      cmd.kind = k;
      known = true;
    }
  }
  if (!known) {
    return Bad(Field(where, "cmd"),
               "unknown command '" + name + "' (body, shift, lift, foot, down, wait)");
  }
  TRAJLIB_ASSIGN_OR_RETURN(cmd.duration, Duration(c, where));
  switch (cmd.kind) {
    case DemoCommandKind::kBody:
      return ParseBody(c, where, cmd);
    case DemoCommandKind::kShift:
      return ParseShift(c, where, cmd);
    case DemoCommandKind::kWait:
      TRAJLIB_RETURN_IF_ERROR(OnlyFields(c, where, {"cmd", "duration"}));
      return cmd;
    default:
      return ParseLegCommand(c, where, cmd);
  }
}

StatusOr<DemoTerrain> ParseTerrain(const json& t) {
  const std::string where = "terrain";
  if (!t.is_object()) return Bad(where, "not an object");
  TRAJLIB_RETURN_IF_ERROR(OnlyFields(t, where, {"kind", "boards", "seed", "runout", "resolution"}));
  DemoTerrain d;
  TRAJLIB_ASSIGN_OR_RETURN(d.kind, Text(t, where, "kind"));
  TRAJLIB_ASSIGN_OR_RETURN(const double boards, Number(t, where, "boards"));
  if (boards != std::floor(boards) || boards < 1 || boards > 8) {
    return Bad(Field(where, "boards"), "not a whole number 1..8");
  }
  d.boards = static_cast<int>(boards);
  const auto seed = t.find("seed");
  if (seed == t.end()) return Bad(Field(where, "seed"), "missing");
  if (!seed->is_number_unsigned()) return Bad(Field(where, "seed"), "not a whole number >= 0");
  d.seed = seed->get<uint64_t>();
  TRAJLIB_ASSIGN_OR_RETURN(d.runout, Number(t, where, "runout", 0.3));
  if (d.runout < 0 || d.runout > kMaxRunout) {
    return Bad(Field(where, "runout"),
               "not within 0.." + std::to_string(static_cast<int>(kMaxRunout)) + " m");
  }
  TRAJLIB_ASSIGN_OR_RETURN(d.resolution, Number(t, where, "resolution", 0.005));
  return d;
}

StatusOr<DemoStart> ParseStart(const json& s) {
  const std::string where = "start";
  if (!s.is_object()) return Bad(where, "not an object");
  TRAJLIB_RETURN_IF_ERROR(OnlyFields(s, where, {"x", "y", "yaw"}));
  DemoStart d;
  TRAJLIB_ASSIGN_OR_RETURN(d.x, Number(s, where, "x"));
  TRAJLIB_ASSIGN_OR_RETURN(d.y, Number(s, where, "y"));
  TRAJLIB_ASSIGN_OR_RETURN(d.yaw, Number(s, where, "yaw", 0.0));
  return d;
}

ojson LegList(const std::array<bool, kNumLegs>& support) {
  ojson list = ojson::array();
  for (Leg leg : kAllLegs) {
    if (support[leg]) list.push_back(std::string(LegName(leg)));
  }
  return list;
}

ojson CommandJson(const DemoCommand& c) {
  ojson j{{"cmd", std::string(DemoCommandName(c.kind))}};
  switch (c.kind) {
    case DemoCommandKind::kBody: {
      const std::array<const char*, 6> names = {"dx", "dy", "dz", "droll", "dpitch", "dyaw"};
      for (int k = 0; k < 6; ++k) {
        const double v = k < 3 ? c.translation[k] : c.rotation[k - 3];
        if (v != 0) j[names[k]] = v;
      }
      break;
    }
    case DemoCommandKind::kShift: {
      int n = 0, missing = 0;
      for (Leg leg : kAllLegs) {
        if (c.support[leg]) {
          ++n;
        } else {
          missing = leg;
        }
      }
      if (n == 3) {
        j["away"] = std::string(LegName(static_cast<Leg>(missing)));
      } else {
        j["legs"] = LegList(c.support);
      }
      j["margin"] = c.margin;
      if (c.shift_height.has_value()) j["height"] = *c.shift_height;
      if (c.orient) j["orient"] = true;
      break;
    }
    case DemoCommandKind::kLift:
      j["leg"] = std::string(LegName(c.leg));
      j["height"] = c.lift_height;
      break;
    case DemoCommandKind::kFoot:
      j["leg"] = std::string(LegName(c.leg));
      j["frame"] = c.frame == FootFrame::kBody ? "body" : "terrain";
      j["x"] = c.point.x();
      j["y"] = c.point.y();
      j["z"] = c.point.z();
      if (c.translation.x() != 0) j["dx"] = c.translation.x();
      if (c.translation.y() != 0) j["dy"] = c.translation.y();
      if (c.translation.z() != 0) j["dz"] = c.translation.z();
      break;
    case DemoCommandKind::kDown:
      j["leg"] = std::string(LegName(c.leg));
      if (c.point.z() != -kDownPress) j["z"] = c.point.z();
      break;
    case DemoCommandKind::kWait:
      break;
  }
  if (c.dynamic) j["dynamic"] = true;
  j["duration"] = c.duration;
  return j;
}

}  // namespace

std::string_view DemoCommandName(DemoCommandKind kind) {
  switch (kind) {
    case DemoCommandKind::kBody:
      return "body";
    case DemoCommandKind::kShift:
      return "shift";
    case DemoCommandKind::kLift:
      return "lift";
    case DemoCommandKind::kFoot:
      return "foot";
    case DemoCommandKind::kDown:
      return "down";
    case DemoCommandKind::kWait:
    default:
      return "wait";
  }
}

StatusOr<Leg> ParseLegName(std::string_view name) {
  for (Leg leg : kAllLegs) {
    if (name == LegName(leg)) return leg;
  }
  std::string m("unknown leg '");
  m.append(name);
  m.append("' (FL, FR, HL, HR)");
  return Status::InvalidArgument(std::move(m));
}

StatusOr<DemoScript> ParseDemoScript(std::string_view json_text) {
  json doc;
  try {
    doc = json::parse(json_text.begin(), json_text.end());
  } catch (const json::exception& e) {  // the parser's, with the byte offset
    return Status::InvalidArgument(std::string("not JSON: ").append(e.what()));
  }
  if (!doc.is_object()) return Status::InvalidArgument("the script is not a JSON object");
  TRAJLIB_RETURN_IF_ERROR(OnlyFields(doc, "", {"name", "note", "terrain", "start", "commands"}));
  DemoScript s;
  TRAJLIB_ASSIGN_OR_RETURN(s.name, Text(doc, "", "name", ""));
  TRAJLIB_ASSIGN_OR_RETURN(s.note, Text(doc, "", "note", ""));
  if (doc.contains("terrain")) {
    TRAJLIB_ASSIGN_OR_RETURN(DemoTerrain t, ParseTerrain(doc.at("terrain")));
    s.terrain = std::move(t);
  }
  if (doc.contains("start")) {
    TRAJLIB_ASSIGN_OR_RETURN(const DemoStart start, ParseStart(doc.at("start")));
    s.start = start;
  }
  const auto commands = doc.find("commands");
  if (commands == doc.end()) return Status::InvalidArgument("commands: missing");
  if (!commands->is_array()) return Status::InvalidArgument("commands: not an array");
  if (commands->empty()) return Status::InvalidArgument("commands: empty");
  for (size_t i = 0; i < commands->size(); ++i) {
    TRAJLIB_ASSIGN_OR_RETURN(DemoCommand c,
                             ParseCommand((*commands)[i], "commands[" + std::to_string(i) + "]"));
    s.commands.push_back(c);
  }
  return s;
}

StatusOr<DemoScript> LoadDemoScript(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::NotFound(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::Io(path + ": read failed");
  StatusOr<DemoScript> s = ParseDemoScript(text.str());
  if (!s.ok()) return s.status().WithContext(path);
  return s;
}

std::string DemoScriptToJson(const DemoScript& s) {
  ojson doc = ojson::object();
  if (!s.name.empty()) doc["name"] = s.name;
  if (!s.note.empty()) doc["note"] = s.note;
  if (s.terrain.has_value()) {
    doc["terrain"] = {{"kind", s.terrain->kind},
                      {"boards", s.terrain->boards},
                      {"seed", s.terrain->seed},
                      {"runout", s.terrain->runout},
                      {"resolution", s.terrain->resolution}};
  }
  if (s.start.has_value())
    doc["start"] = {{"x", s.start->x}, {"y", s.start->y}, {"yaw", s.start->yaw}};
  ojson list = ojson::array();
  for (const DemoCommand& c : s.commands) list.push_back(CommandJson(c));
  doc["commands"] = std::move(list);
  // One command per line: readable, and diffs show which command changed.
  std::string out = "{";
  bool first = true;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (it.key() == "commands") continue;
    out.append(first ? "\n  " : ",\n  ");
    first = false;
    out.append(ojson(it.key()).dump()).append(": ").append(it.value().dump());
  }
  out.append(first ? "\n  " : ",\n  ").append("\"commands\": [");
  for (size_t i = 0; i < doc["commands"].size(); ++i) {
    out.append(i == 0 ? "\n    " : ",\n    ").append(doc["commands"][i].dump());
  }
  out.append("\n  ]\n}\n");
  return out;
}

}  // namespace trajlib::dog::sim
