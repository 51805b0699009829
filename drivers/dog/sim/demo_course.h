// The course a demonstration script names (demo_script.h's "terrain" and "start"): its terrain
// regenerated from the seed, its name, and where the trunk starts on it. `trajlib-dog demo` and
// exp-demos build the same course from a script this way.
#pragma once

#include <cstdint>
#include <string>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/demo_script.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

/// The generated course: GenerateTerrain(kind, seed) with `boards` boards at `resolution`, and
/// `runout` m of flat ground appended (AppendRunout). kInvalidArgument for an unknown kind and
/// the generator's refusals. Pure and thread-safe.
StatusOr<Heightmap> DemoCourse(const DemoTerrain& terrain);

/// The course's name, "KIND-Bb-sSEED" (e.g. "modular-rocks-2b-s1"): what a recording of it is
/// tagged with and the name exp-demos stores it under.
std::string DemoCourseName(const DemoTerrain& terrain);

/// Where the trunk starts on a generated course: the script's start when it has one, otherwise
/// CourseStart() facing +x.
DemoStart DemoCourseStart(const DemoScript& script);

/// A script recorded as `trajlib-dog demo --seed SEED` records it on `course`: a world with the
/// servo and motion-capture noise of seed `seed`, the trunk reset at DemoCourseStart(script),
/// then RunDemo. Errors: DogWorld::Create's and RunDemo's (a fall is a result).
StatusOr<DemoRunResult> RecordOnCourse(const DemoScript& script, const Heightmap& course,
                                       uint64_t seed, const DemoRunOptions& options = {});

}  // namespace trajlib::dog::sim
