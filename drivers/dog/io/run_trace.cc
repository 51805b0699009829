// Run traces of the LittleDog and their JSON format.
#include "drivers/dog/io/run_trace.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <system_error>

namespace trajlib::dog {
namespace {

using json = nlohmann::json;

Status FieldError(std::string_view source, const std::string& field, const char* what) {
  std::string m(source);
  m.append(": ").append(field).append(" ").append(what);
  return Status::InvalidArgument(std::move(m));
}

template <typename Vector>
json Numbers(const Vector& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

// The member `key` of object `j`, or nullptr when it is missing.
const json* Member(const json& j, const char* key) {
  const auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

Status ReadNumber(const json& j, const char* key, std::string_view source, const std::string& at,
                  double* out) {
  const json* v = Member(j, key);
  const std::string field = at.empty() ? std::string(key) : at + "." + key;
  if (v == nullptr) return FieldError(source, field, "is missing");
  if (!v->is_number()) return FieldError(source, field, "must be a number");
  *out = v->get<double>();
  if (!std::isfinite(*out)) return FieldError(source, field, "is not a finite number");
  return Status::Ok();
}

Status ReadBool(const json& j, const char* key, std::string_view source, const std::string& at,
                bool* out) {
  const json* v = Member(j, key);
  const std::string field = at.empty() ? std::string(key) : at + "." + key;
  if (v == nullptr) return FieldError(source, field, "is missing");
  if (!v->is_boolean()) return FieldError(source, field, "must be true or false");
  *out = v->get<bool>();
  return Status::Ok();
}

Status ReadString(const json& j, const char* key, std::string_view source, std::string* out) {
  const json* v = Member(j, key);
  if (v == nullptr) return FieldError(source, key, "is missing");
  if (!v->is_string()) return FieldError(source, key, "must be a string");
  *out = v->get<std::string>();
  return Status::Ok();
}

Status ReadUnsigned(const json& j, const char* key, std::string_view source, const std::string& at,
                    uint64_t* out) {
  const json* v = Member(j, key);
  const std::string field = at.empty() ? std::string(key) : at + "." + key;
  if (v == nullptr) return FieldError(source, field, "is missing");
  if (!v->is_number_unsigned()) return FieldError(source, field, "must be a non-negative integer");
  *out = v->get<uint64_t>();
  return Status::Ok();
}

// A fixed-size vector of finite numbers, e.g. "start": [x, y, yaw].
template <int N>
Status ReadVector(const json& j, const char* key, std::string_view source, const std::string& at,
                  Eigen::Matrix<double, N, 1>* out) {
  const json* v = Member(j, key);
  const std::string field = at.empty() ? std::string(key) : at + "." + key;
  if (v == nullptr) return FieldError(source, field, "is missing");
  if (!v->is_array() || v->size() != N) {
    std::string what("must hold ");
    what.append(std::to_string(N)).append(" numbers");
    return FieldError(source, field, what.c_str());
  }
  for (int i = 0; i < N; ++i) {
    const json& x = (*v)[static_cast<size_t>(i)];
    const std::string element = field + "[" + std::to_string(i) + "]";
    if (!x.is_number()) return FieldError(source, element, "must be a number");
    (*out)[i] = x.get<double>();
    if (!std::isfinite((*out)[i])) return FieldError(source, element, "is not a finite number");
  }
  return Status::Ok();
}

const json* ReadArray(const json& j, const char* key, std::string_view source, Status* error) {
  const json* v = Member(j, key);
  if (v == nullptr) {
    *error = FieldError(source, key, "is missing");
  } else if (!v->is_array()) {
    *error = FieldError(source, key, "must be an array");
    v = nullptr;
  }
  return v;
}

}  // namespace

std::string DogRunTraceToJson(const DogRunTrace& trace) {
  json body = json::array();
  for (const DogRunTrace::BodySample& b : trace.body) {
    body.push_back(json{{"t", b.time}, {"p", Numbers(b.position)}, {"yaw", b.yaw}});
  }
  json steps = json::array();
  for (const DogRunTrace::TakenStep& s : trace.steps) {
    steps.push_back(json{{"t", s.time},
                         {"leg", static_cast<int>(s.leg)},
                         {"target", Numbers(s.target)},
                         {"landed", Numbers(s.landed)},
                         {"segment", s.segment},
                         {"slowed", s.slowed},
                         {"planned", s.planned},
                         {"skipped_ahead", s.skipped_ahead}});
    if (s.behaviour) steps.back()["behaviour"] = true;
  }
  json doc{{"terrain", trace.terrain},
           {"library", trace.library},
           {"mode", trace.mode},
           {"seed", trace.seed},
           {"start", Numbers(trace.start)},
           {"goal", Numbers(trace.goal)},
           {"goal_radius", trace.goal_radius},
           {"body", std::move(body)},
           {"steps", std::move(steps)},
           {"plan_seconds", trace.plan_seconds},
           {"reached", trace.reached},
           {"fell", trace.fell},
           {"execution_time_s", trace.execution_time_s},
           {"end", trace.end}};
  if (trace.end_position.has_value()) doc["end_position"] = Numbers(*trace.end_position);
  return doc.dump();
}

StatusOr<DogRunTrace> ParseDogRunTrace(std::string_view json_text, std::string_view source) {
  const json doc = json::parse(json_text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return FieldError(source, "the document", "is not valid JSON");
  if (!doc.is_object()) return FieldError(source, "the document", "must be a JSON object");
  DogRunTrace t;
  TRAJLIB_RETURN_IF_ERROR(ReadString(doc, "terrain", source, &t.terrain));
  TRAJLIB_RETURN_IF_ERROR(ReadString(doc, "library", source, &t.library));
  TRAJLIB_RETURN_IF_ERROR(ReadString(doc, "mode", source, &t.mode));
  if (t.mode != "sequential" && t.mode != "library") {
    return FieldError(source, "mode", "must be \"sequential\" or \"library\"");
  }
  TRAJLIB_RETURN_IF_ERROR(ReadUnsigned(doc, "seed", source, "", &t.seed));
  TRAJLIB_RETURN_IF_ERROR(ReadVector<3>(doc, "start", source, "", &t.start));
  TRAJLIB_RETURN_IF_ERROR(ReadVector<2>(doc, "goal", source, "", &t.goal));
  TRAJLIB_RETURN_IF_ERROR(ReadNumber(doc, "goal_radius", source, "", &t.goal_radius));

  Status error;
  const json* body = ReadArray(doc, "body", source, &error);
  if (body == nullptr) return error;
  for (size_t i = 0; i < body->size(); ++i) {
    const json& b = (*body)[i];
    const std::string at = "body[" + std::to_string(i) + "]";
    if (!b.is_object()) return FieldError(source, at, "must be an object");
    DogRunTrace::BodySample sample;
    TRAJLIB_RETURN_IF_ERROR(ReadNumber(b, "t", source, at, &sample.time));
    TRAJLIB_RETURN_IF_ERROR(ReadVector<3>(b, "p", source, at, &sample.position));
    TRAJLIB_RETURN_IF_ERROR(ReadNumber(b, "yaw", source, at, &sample.yaw));
    t.body.push_back(sample);
  }

  const json* steps = ReadArray(doc, "steps", source, &error);
  if (steps == nullptr) return error;
  for (size_t i = 0; i < steps->size(); ++i) {
    const json& s = (*steps)[i];
    const std::string at = "steps[" + std::to_string(i) + "]";
    if (!s.is_object()) return FieldError(source, at, "must be an object");
    DogRunTrace::TakenStep step;
    TRAJLIB_RETURN_IF_ERROR(ReadNumber(s, "t", source, at, &step.time));
    const json* leg = Member(s, "leg");
    if (leg == nullptr) return FieldError(source, at + ".leg", "is missing");
    if (!leg->is_number_integer() || leg->get<int64_t>() < 0 || leg->get<int64_t>() >= kNumLegs) {
      return FieldError(source, at + ".leg", "must be a leg index 0..3 (FL FR HL HR)");
    }
    step.leg = static_cast<Leg>(leg->get<int>());
    TRAJLIB_RETURN_IF_ERROR(ReadVector<3>(s, "target", source, at, &step.target));
    TRAJLIB_RETURN_IF_ERROR(ReadVector<3>(s, "landed", source, at, &step.landed));
    TRAJLIB_RETURN_IF_ERROR(ReadUnsigned(s, "segment", source, at, &step.segment));
    TRAJLIB_RETURN_IF_ERROR(ReadBool(s, "slowed", source, at, &step.slowed));
    TRAJLIB_RETURN_IF_ERROR(ReadBool(s, "planned", source, at, &step.planned));
    TRAJLIB_RETURN_IF_ERROR(ReadBool(s, "skipped_ahead", source, at, &step.skipped_ahead));
    if (Member(s, "behaviour") != nullptr) {
      TRAJLIB_RETURN_IF_ERROR(ReadBool(s, "behaviour", source, at, &step.behaviour));
    }
    t.steps.push_back(step);
  }

  const json* plans = ReadArray(doc, "plan_seconds", source, &error);
  if (plans == nullptr) return error;
  for (size_t i = 0; i < plans->size(); ++i) {
    const json& p = (*plans)[i];
    const std::string at = "plan_seconds[" + std::to_string(i) + "]";
    if (!p.is_number()) return FieldError(source, at, "must be a number");
    if (!std::isfinite(p.get<double>())) return FieldError(source, at, "is not a finite number");
    t.plan_seconds.push_back(p.get<double>());
  }
  TRAJLIB_RETURN_IF_ERROR(ReadBool(doc, "reached", source, "", &t.reached));
  TRAJLIB_RETURN_IF_ERROR(ReadBool(doc, "fell", source, "", &t.fell));
  TRAJLIB_RETURN_IF_ERROR(ReadNumber(doc, "execution_time_s", source, "", &t.execution_time_s));
  if (Member(doc, "end") != nullptr)
    TRAJLIB_RETURN_IF_ERROR(ReadString(doc, "end", source, &t.end));
  if (Member(doc, "end_position") != nullptr) {
    Eigen::Vector3d p;
    TRAJLIB_RETURN_IF_ERROR(ReadVector<3>(doc, "end_position", source, "", &p));
    t.end_position = p;
  }
  return t;
}

StatusOr<DogRunTrace> ReadDogRunTrace(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status::NotFound(path + ": no such file");
  if (std::filesystem::is_directory(path, ec)) return Status::Io(path + ": is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Io(path + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Status::Io(path + ": cannot be read");
  return ParseDogRunTrace(text.str(), path);
}

Status WriteDogRunTrace(const DogRunTrace& trace, const std::string& path) {
  // Written beside `path` and renamed over it: a failed write leaves neither half a trace nor
  // the file it would have replaced changed.
  const std::string part = path + ".part";
  {
    std::ofstream out(part, std::ios::binary | std::ios::trunc);
    if (!out) return Status::Io("cannot write '" + part + "'");
    out << DogRunTraceToJson(trace) << "\n";
    out.close();
    if (!out) {
      std::remove(part.c_str());
      return Status::Io("cannot write '" + part + "'");
    }
  }
  std::error_code ec;
  std::filesystem::rename(part, path, ec);
  if (ec) {
    std::remove(part.c_str());
    return Status::Io("cannot write '" + path + "': " + ec.message());
  }
  return Status::Ok();
}

}  // namespace trajlib::dog
