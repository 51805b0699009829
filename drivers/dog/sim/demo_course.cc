// The course of a demonstration script (see demo_course.h).
#include "drivers/dog/sim/demo_course.h"

#include <Eigen/Core>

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

}  // namespace trajlib::dog::sim
