// A LittleDog run's result as JSON: one set of field names for `trajlib-dog run --json` and
// exp-dog-table31.
#pragma once

#include <nlohmann/json.hpp>

#include "clients/dog/dog_run.h"

namespace trajlib::dog {

/// {"reached", "fell", "planner_invocations", "planning_time_s", "execution_time_s", "steps",
/// "behaviours", "steps_skipped", "end", "unsafe", "rejections", "slowed", "penalties",
/// "fall_penalized", "backups", "contact_wait_s", "cpu_s"} (the trace is not included).
inline nlohmann::json DogRunResultJson(const DogRunResult& r) {
  return nlohmann::json{{"reached", r.reached},
                        {"fell", r.fell},
                        {"planner_invocations", r.planner_invocations},
                        {"planning_time_s", r.planning_time_s},
                        {"execution_time_s", r.execution_time_s},
                        {"steps", r.steps},
                        {"behaviours", r.behaviours},
                        {"steps_skipped", r.steps_skipped},
                        {"end", r.end},
                        {"unsafe", r.unsafe},
                        {"rejections", r.rejections},
                        {"slowed", r.slowed},
                        {"penalties", r.penalties},
                        {"fall_penalized", r.fall_penalized},
                        {"backups", r.backups},
                        {"contact_wait_s", r.contact_wait_s},
                        {"cpu_s", r.cpu_s}};
}

}  // namespace trajlib::dog
