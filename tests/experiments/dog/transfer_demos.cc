// The shipped demonstrations as transfer sources (see transfer_demos.h).
#include "tests/experiments/dog/transfer_demos.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <utility>

#include "drivers/dog/segmentation.h"
#include "drivers/dog/sim/demo_course.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"

namespace trajlib::experiments {

namespace sim = dog::sim;

StatusOr<std::vector<Source>> RecordDemos(const std::string& demos_dir, const std::string& only,
                                          const char* program) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(demos_dir)) {
    const std::string f = e.path().filename().string();
    if (e.path().extension() == ".json" && (only.empty() || f.find(only) != std::string::npos)) {
      files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  std::map<std::string, Source> by_course;
  for (const std::string& path : files) {
    TRAJLIB_ASSIGN_OR_RETURN(const sim::DemoScript script, sim::LoadDemoScript(path));
    if (!script.terrain.has_value()) continue;
    const std::string course = sim::DemoCourseName(*script.terrain);
    Source& src = by_course[course];
    if (src.name.empty()) {
      src.name = course;
      TRAJLIB_ASSIGN_OR_RETURN(src.terrain, sim::DemoCourse(*script.terrain));
    }
    TRAJLIB_ASSIGN_OR_RETURN(const sim::DemoRunResult run,
                             sim::RecordOnCourse(script, src.terrain, 1));
    const std::string name =
        script.name.empty() ? std::filesystem::path(path).stem().string() : script.name;
    if (!run.completed) {
      std::fprintf(stderr, "%s: %s left out: %s\n", program, name.c_str(), run.report.c_str());
      continue;
    }
    TRAJLIB_ASSIGN_OR_RETURN(const dog::Segmentation seg, dog::Segment(run.recording, name));
    records::Trajectory t = dog::BehaviourTrajectory(seg.steps, name, "");
    t.set_id(src.demos.size() + 1);
    src.demos.push_back(name);
    src.libraries.push_back({t});
    src.steps.push_back(seg.steps);
  }
  std::vector<Source> out;
  for (auto& [name, src] : by_course) {
    if (!src.demos.empty()) out.push_back(std::move(src));
  }
  return out;
}

}  // namespace trajlib::experiments
