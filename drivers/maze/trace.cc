// Trial traces and their JSON format.
#include "drivers/maze/trace.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace trajlib::maze {
namespace {

using json = nlohmann::json;

Status FieldError(std::string_view source, const std::string& field, const char* what) {
  std::string m(source);
  m.append(": ").append(field).append(" ").append(what);
  return Status::InvalidArgument(m);
}

template <size_t N>
Status ReadNumbers(const json& j, std::string_view source, const std::string& field,
                   std::array<double, N>* out) {
  if (!j.is_array() || j.size() != N) {
    return FieldError(source, field, N == 4 ? "must hold 4 numbers" : "must hold 2 numbers");
  }
  for (size_t i = 0; i < N; ++i) {
    if (!j[i].is_number() || !std::isfinite(j[i].get<double>())) {
      return FieldError(source, field + "[" + std::to_string(i) + "]", "is not a finite number");
    }
    (*out)[i] = j[i].get<double>();
  }
  return Status::Ok();
}

}  // namespace

std::string TracesToJson(const std::vector<TrialTrace>& traces) {
  json all = json::array();
  for (const TrialTrace& t : traces) {
    json steps = json::array();
    for (const TraceStep& s : t.steps) {
      steps.push_back(
          json{{"s", s.state}, {"a", s.action}, {"segment", s.segment}, {"d", s.distance}});
    }
    json trace{{"maze", t.maze}, {"library", t.library},      {"index", t.index},
               {"end", t.end},   {"steps", std::move(steps)}, {"stalls", t.stalls}};
    if (t.hole >= 0) trace["hole"] = t.hole;
    if (t.period_s > 0) trace["period"] = t.period_s;
    all.push_back(std::move(trace));
  }
  return json{{"traces", std::move(all)}}.dump();
}

StatusOr<std::vector<TrialTrace>> ParseTraces(std::string_view json_text, std::string_view source) {
  const json doc = json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return FieldError(source, "the document", "is not valid JSON");
  if (!doc.is_object() || !doc.contains("traces") || !doc["traces"].is_array()) {
    return FieldError(source, "traces", "must be an array");
  }
  std::vector<TrialTrace> out;
  for (size_t k = 0; k < doc["traces"].size(); ++k) {
    const json& t = doc["traces"][k];
    const std::string at = "traces[" + std::to_string(k) + "]";
    if (!t.is_object()) return FieldError(source, at, "must be an object");
    TrialTrace trace;
    for (const char* f : {"maze", "library", "end"}) {
      if (!t.contains(f) || !t[f].is_string()) {
        return FieldError(source, at + "." + f, "must be a string");
      }
    }
    if (!t.contains("index") || !t["index"].is_number_integer()) {
      return FieldError(source, at + ".index", "must be an integer");
    }
    if (!t.contains("steps") || !t["steps"].is_array()) {
      return FieldError(source, at + ".steps", "must be an array");
    }
    trace.maze = t["maze"].get<std::string>();
    trace.library = t["library"].get<std::string>();
    trace.end = t["end"].get<std::string>();
    trace.index = t["index"].get<int>();
    for (size_t i = 0; i < t["steps"].size(); ++i) {
      const json& s = t["steps"][i];
      const std::string sat = at + ".steps[" + std::to_string(i) + "]";
      if (!s.is_object()) return FieldError(source, sat, "must be an object");
      TraceStep step;
      TRAJLIB_RETURN_IF_ERROR(ReadNumbers(s.value("s", json()), source, sat + ".s", &step.state));
      TRAJLIB_RETURN_IF_ERROR(ReadNumbers(s.value("a", json()), source, sat + ".a", &step.action));
      if (!s.contains("segment") || !s["segment"].is_number_unsigned()) {
        return FieldError(source, sat + ".segment", "must be a non-negative integer");
      }
      step.segment = s["segment"].get<uint64_t>();
      if (!s.contains("d") || !s["d"].is_number() || !std::isfinite(s["d"].get<double>())) {
        return FieldError(source, sat + ".d", "must be a finite number");
      }
      step.distance = s["d"].get<double>();
      trace.steps.push_back(step);
    }
    if (t.contains("hole")) {
      if (!t["hole"].is_number_integer() || t["hole"].get<int64_t>() < -1 ||
          t["hole"].get<int64_t>() > 1000000) {
        return FieldError(source, at + ".hole", "must be a hole index");
      }
      trace.hole = t["hole"].get<int>();
    }
    if (t.contains("period")) {
      if (!t["period"].is_number() || !(t["period"].get<double>() > 0) ||
          !std::isfinite(t["period"].get<double>())) {
        return FieldError(source, at + ".period", "must be a finite number > 0 (s)");
      }
      trace.period_s = t["period"].get<double>();
    }
    if (t.contains("stalls")) {
      if (!t["stalls"].is_array()) return FieldError(source, at + ".stalls", "must be an array");
      for (size_t i = 0; i < t["stalls"].size(); ++i) {
        const json& k = t["stalls"][i];
        if (!k.is_number_integer() || k.get<int64_t>() < 0 ||
            k.get<int64_t>() >= static_cast<int64_t>(trace.steps.size())) {
          return FieldError(source, at + ".stalls[" + std::to_string(i) + "]",
                            "must be a step index of the trace");
        }
        trace.stalls.push_back(k.get<int>());
      }
    }
    out.push_back(std::move(trace));
  }
  return out;
}

StatusOr<std::vector<TrialTrace>> ReadTraceFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::NotFound(path + ": no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Io(path + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseTraces(text.str(), path);
}

}  // namespace trajlib::maze
