// Seeded LittleDog libraries for bench-policy-query: a behaviour library of synthetic
// demonstrations cut into steps by the server's segmentation, the same steps as a step library
// of planner steps, and query states near them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "records.pb.h"

namespace trajlib::bench {

/// A behaviour library (robot dog, kind "behaviour", the dog metric, terrain "bench") of exactly
/// `steps` demonstrated steps (>= 1): synthetic crawls of up to 20 steps each (legs HR FR HL FL
/// in turn, 0.3 s on four feet and 0.4 s with one lifted, 100 Hz rows, the home pose, the trunk
/// 0.1 m/s along a seeded heading from a seeded start in x 0..2 m, y -0.5..0.5 m), each cut by
/// dog::Segment into one trajectory (dog::BehaviourTrajectory, ids 1, 2, ...). Deterministic in
/// `seed`. Throws std::runtime_error if the segmentation refuses a crawl (it does not).
records::LibraryFile SyntheticBehaviourLibrary(const std::string& name, size_t steps,
                                               uint64_t seed);

/// The steps of `behaviours` as planner steps: a dog step library (kind "step") named `name`
/// with the same trajectories, ids and states (each step's four start feet) and, as each
/// step's action, its first moving leg and that foot's end position (leg, x, y, z); no
/// behaviours. So both libraries index the very same states.
records::LibraryFile StepLibraryOf(const records::LibraryFile& behaviours, const std::string& name);

/// `n` dog query states (12 numbers each, back to back): the start feet of uniformly drawn
/// steps of `library`, all four shifted by one offset of up to 3 cm in x and y, each foot then
/// by up to 1 cm more in x and y and 5 mm in z: a robot near, but not on, a stored step.
std::vector<double> DogQueryStates(const records::LibraryFile& library, std::mt19937_64& rng,
                                   size_t n);

}  // namespace trajlib::bench
