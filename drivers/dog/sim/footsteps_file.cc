// Footsteps files (see footsteps_file.h).
#include "drivers/dog/sim/footsteps_file.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <utility>

#include "drivers/dog/body_pose.h"
#include "drivers/dog/sim/demo_script.h"
#include "drivers/dog/stance.h"

namespace trajlib::dog::sim {
namespace {

using json = nlohmann::json;

// A step's number, finite; kInvalidArgument "AT.KEY ..." otherwise.
StatusOr<double> StepNumber(const json& s, const char* key, const std::string& at) {
  const auto it = s.find(key);
  if (it == s.end()) return Status::InvalidArgument(at + "." + key + " is missing");
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    return Status::InvalidArgument(at + "." + key + " must be a finite number (m)");
  }
  return it->get<double>();
}

}  // namespace

StatusOr<std::vector<Footstep>> ParseFootsteps(std::string_view text, const std::string& label,
                                               const Heightmap& terrain) {
  const std::string prefix = label + ": ";
  const json doc = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Status::InvalidArgument(prefix + "not valid JSON");
  const json* list = &doc;
  if (doc.is_object()) {
    const auto listed = doc.find("steps");
    list = listed == doc.end() ? nullptr : &*listed;
  }
  if (list == nullptr || !list->is_array()) {
    return Status::InvalidArgument(prefix + "expected an array of steps, or {\"steps\": [...]}");
  }
  std::vector<Footstep> steps;
  steps.reserve(list->size());
  for (size_t i = 0; i < list->size(); ++i) {
    const json& s = (*list)[i];
    const std::string at = prefix + "steps[" + std::to_string(i) + "]";
    if (!s.is_object()) return Status::InvalidArgument(at + " must be an object");
    const auto leg_field = s.find("leg");
    if (leg_field == s.end() || !leg_field->is_string()) {
      return Status::InvalidArgument(at + ".leg must be a leg name (FL, FR, HL, HR)");
    }
    StatusOr<Leg> leg = ParseLegName(leg_field->get<std::string>());
    if (!leg.ok()) return leg.status().WithContext(at);
    TRAJLIB_ASSIGN_OR_RETURN(const double x, StepNumber(s, "x", at));
    TRAJLIB_ASSIGN_OR_RETURN(const double y, StepNumber(s, "y", at));
    if (!terrain.Contains(x, y)) {
      char m[160];
      std::snprintf(m, sizeof m, ": (%g, %g) is off the terrain (x %g..%g, y %g..%g m)", x, y,
                    terrain.x0(), terrain.x_max(), terrain.y0(), terrain.y_max());
      return Status::InvalidArgument(at + m);
    }
    Footstep f{*leg, FootholdOn(terrain, x, y)};
    if (s.contains("z")) {
      TRAJLIB_ASSIGN_OR_RETURN(f.target.z(), StepNumber(s, "z", at));
    }
    steps.push_back(f);
  }
  return steps;
}

Status CheckFootstepsReachable(const std::string& label, const Heightmap& terrain,
                               const Vector12d& start, const std::vector<Footstep>& steps) {
  Stance stance(start);
  for (size_t i = 0; i < steps.size(); ++i) {
    const Footstep& f = steps[i];
    stance.feet.segment<3>(3 * f.leg) = f.target;
    const Status reach = CheckReachable(ImpliedBodyPose(terrain, stance), stance);
    if (!reach.ok()) {
      char target[96];
      std::snprintf(target, sizeof target, " (%s to %.4g, %.4g, %.4g)",
                    std::string(LegName(f.leg)).c_str(), f.target.x(), f.target.y(), f.target.z());
      return Status::InvalidArgument(
          label + ": steps[" + std::to_string(i) + "]" + target +
          ": out of reach from the body pose after it: " + reach.message());
    }
  }
  return Status::Ok();
}

}  // namespace trajlib::dog::sim
