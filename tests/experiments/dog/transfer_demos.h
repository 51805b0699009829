// The shipped demonstrations recorded in MuJoCo and grouped by the course they were recorded on:
// the sources of exp-transfer and exp-transfer-batch.
#pragma once

#include <string>
#include <vector>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::experiments {

/// One source terrain and the demonstrations recorded on it.
struct Source {
  std::string name;
  dog::Heightmap terrain;
  std::vector<std::string> demos;                           ///< script names
  std::vector<std::vector<records::Trajectory>> libraries;  ///< one per demo
  std::vector<std::vector<dog::BehaviourStep>> steps;       ///< the same, as steps
};

/// Records every script (*.json) of `demos_dir` whose file name contains `only` (empty: all) on
/// its course (world seed 1) and groups the demonstrations by course, in course-name order. A
/// script that does not complete is left out with a line on stderr naming `program`. Errors: a
/// script that does not load, a course that cannot be built, a recording that does not segment.
StatusOr<std::vector<Source>> RecordDemos(const std::string& demos_dir, const std::string& only,
                                          const char* program);

}  // namespace trajlib::experiments
