// Maze trajectories and libraries of independent uniform random pairs: the data the fault
// experiments and the server tests add, import and query (header only, part of
// trajlib_bench_support; bench_support.h's RandomMazeTrajectory is a random walk instead).
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include "records.pb.h"

namespace trajlib::bench {

/// A maze trajectory of `pairs` random state/action pairs drawn from `rng`: positions in
/// [0, 0.3] m, speeds in [-0.1, 0.1] m/s, actions in [-0.007, 0.007] rad.
inline records::Trajectory UniformMazeTrajectory(int pairs, std::mt19937_64& rng,
                                                 records::Origin origin = records::ORIGIN_PLANNER) {
  std::uniform_real_distribution<double> pos(0, 0.3), vel(-0.1, 0.1), act(-0.007, 0.007);
  records::Trajectory t;
  t.set_state_dim(4);
  t.set_action_dim(2);
  t.set_origin(origin);
  for (int i = 0; i < pairs; ++i) {
    for (double v : {pos(rng), pos(rng), vel(rng), vel(rng)}) t.add_states(v);
    for (double v : {act(rng), act(rng)}) t.add_actions(v);
  }
  return t;
}

/// A maze library `name` of `trajectories` such trajectories of `pairs` pairs each.
inline records::LibraryFile UniformMazeLibrary(const std::string& name, int trajectories, int pairs,
                                               std::mt19937_64& rng) {
  records::LibraryFile file;
  file.mutable_library()->set_name(name);
  file.mutable_library()->set_robot(records::ROBOT_MAZE);
  for (int k = 0; k < trajectories; ++k) {
    *file.add_trajectories() = UniformMazeTrajectory(pairs, rng);
  }
  return file;
}

/// The same from a generator seeded with `seed`.
inline records::LibraryFile SeededUniformMazeLibrary(const std::string& name, int trajectories,
                                                     int pairs, uint64_t seed) {
  std::mt19937_64 rng(seed);
  return UniformMazeLibrary(name, trajectories, pairs, rng);
}

}  // namespace trajlib::bench
