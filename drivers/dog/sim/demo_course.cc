// The course of a demonstration script (see demo_course.h).
#include "drivers/dog/sim/demo_course.h"

#include <Eigen/Core>

#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog::sim {

StatusOr<Heightmap> DemoCourse(const DemoTerrain& terrain) {
  TRAJLIB_ASSIGN_OR_RETURN(const TerrainKind kind, ParseTerrainKind(terrain.kind));
  TerrainOptions options;
  options.boards = terrain.boards;
  options.resolution = terrain.resolution;
  TRAJLIB_ASSIGN_OR_RETURN(const Heightmap course, GenerateTerrain(kind, terrain.seed, options));
  return AppendRunout(course, terrain.runout);
}

std::string DemoCourseName(const DemoTerrain& terrain) {
  return terrain.kind + "-" + std::to_string(terrain.boards) + "b-s" + std::to_string(terrain.seed);
}

DemoStart DemoCourseStart(const DemoScript& script) {
  if (script.start.has_value()) return *script.start;
  const Eigen::Vector2d s = CourseStart();
  return DemoStart{s.x(), s.y(), 0.0};
}

StatusOr<DemoRunResult> RecordOnCourse(const DemoScript& script, const Heightmap& course,
                                       uint64_t seed, const DemoRunOptions& options) {
  WorldOptions wo;
  wo.seed = seed;
  wo.disturbances.servo_noise = true;
  wo.disturbances.mocap_noise = true;
  TRAJLIB_ASSIGN_OR_RETURN(DogWorld world, DogWorld::Create(course, wo));
  const DemoStart start = DemoCourseStart(script);
  world.Reset(start.x, start.y, start.yaw);
  return RunDemo(world, script, options);
}

}  // namespace trajlib::dog::sim
