// Transfer of whole libraries (see library_transfer.h).
#include "server/dog/transfer/library_transfer.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <thread>
#include <utility>

#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/kinematics.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/step_record.h"

namespace trajlib::dog::transfer {
namespace {

// One step to transfer: its start, and how to write it moved.
struct Pending {
  const TransferSource* source = nullptr;
  uint64_t trajectory = 0;
  uint32_t index = 0;
  Stance start;
  bool behaviour = false;
  BehaviourStep step;  // behaviour
  Step planned;        // planner step
};

BehaviourStep MoveBehaviour(const BehaviourStep& step, const Eigen::Isometry3d& motion,
                            const std::string& terrain) {
  BehaviourStep moved = step;
  moved.terrain = terrain;
  const Eigen::Quaterniond turn(motion.linear());
  for (RecordingRow& row : moved.rows) {
    row.trunk_position = motion * row.trunk_position;
    row.trunk_orientation = (turn * row.trunk_orientation).normalized();
  }
  moved.start = MoveStance(step.start, motion);
  moved.end = MoveStance(step.end, motion);
  return moved;
}

// `behaviour`: the behaviour's step as it is written (modified), else p.step.
records::Trajectory MovedTrajectory(const Pending& p, const Match& m,
                                    const std::string& target_name,
                                    const BehaviourStep* behaviour = nullptr) {
  records::Trajectory t;
  if (p.behaviour) {
    const BehaviourStep moved =
        MoveBehaviour(behaviour != nullptr ? *behaviour : p.step, m.motion, target_name);
    t = BehaviourTrajectory({moved}, "transferred from " + p.source->library, "");
  } else {
    Step s = p.planned;
    s.from = m.motion * s.from;
    s.to = m.motion * s.to;
    t = StepsToTrajectory(MoveStance(p.start, m.motion), {s}, records::ORIGIN_TRANSFER,
                          "transferred from " + p.source->library);
  }
  t.set_origin(records::ORIGIN_TRANSFER);
  records::TransferOrigin* o = t.add_transfers();
  o->set_library(p.source->library);
  o->set_trajectory(p.trajectory);
  o->set_step(p.index);
  o->set_source_terrain(p.source->terrain_name);
  o->set_x(m.frame.origin.x());
  o->set_y(m.frame.origin.y());
  o->set_z(m.frame.origin.z());
  o->set_yaw(m.frame.yaw);
  o->set_error(m.error);
  return t;
}

// Algorithm 2's record of one match (records.proto TransferOrigin).
void SetAlgorithm2(const CheckedMatch& c, std::size_t index, records::TransferOrigin* o) {
  o->set_algorithm(2);
  o->set_match(static_cast<uint32_t>(index));
  o->set_foot_error(c.feet.error);
  o->set_clearance_margin(c.clearance_margin);
  o->set_modified(c.modified);
  for (double d : c.deltas) o->add_deltas(d);
  o->set_fallback(c.by_clearance);
  o->set_chained(c.chained);
}

// The modified behaviour of `step` with per-stance `deltas`: ModifyRows, and the start and end
// feet by forward kinematics of its first and last rows.
StatusOr<BehaviourStep> ModifiedBehaviour(const BehaviourStep& step,
                                          const std::vector<double>& deltas,
                                          const ModificationParams& params) {
  BehaviourStep modified = step;
  TRAJLIB_ASSIGN_OR_RETURN(modified.rows, ModifyRows(step, StepStances(step), deltas, params));
  if (!modified.rows.empty()) {
    modified.start = Stance(FootCentres(modified.rows.front()));
    modified.end = Stance(FootCentres(modified.rows.back()));
  }
  return modified;
}

// Runs `work(i)` for i in [begin, end) on `threads` threads (the calling one included).
template <typename Work>
void Parallel(std::size_t begin, std::size_t end, int threads, const Work& work) {
  std::atomic<size_t> next{begin};
  auto run = [&]() {
    for (size_t i = next++; i < end; i = next++) work(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run);
  run();
  for (std::thread& t : pool) t.join();
}

// Algorithm 2 over the pending steps (TransferLibraries).
/// Every pending step's source frame and feature (empty where its terrain gives none), and the
/// yaws of those that have one, in order: what both algorithms' matchers are prepared with.
struct PlacedSteps {
  std::vector<std::optional<SourceStep>> steps;
  std::vector<double> yaws;
};
PlacedSteps PlaceSourceSteps(const std::vector<Pending>& pending) {
  PlacedSteps placed;
  placed.steps.resize(pending.size());
  for (std::size_t i = 0; i < pending.size(); ++i) {
    StatusOr<SourceStep> step = MakeSourceStep(*pending[i].source->terrain, pending[i].start);
    if (!step.ok()) continue;
    placed.yaws.push_back(step->frame.yaw);
    placed.steps[i] = std::move(step).value();
  }
  return placed;
}

// Demonstrated steps i and n are recorded neighbours: steps next to each other in one
// behaviour trajectory of one source.
bool RecordedNeighbours(const std::vector<Pending>& pending, std::size_t i, std::size_t n) {
  const Pending& a = pending[i];
  const Pending& b = pending[n];
  return a.behaviour && b.behaviour && a.source == b.source && a.trajectory == b.trajectory &&
         (a.index + 1 == b.index || b.index + 1 == a.index);
}

// Whether one of `matches` lies within chain_follow and chain_follow_yaw of `at`.
bool FollowsOn(const std::vector<CheckedMatch>& matches, const LocalFrame& at,
               const Algorithm2Params& params) {
  for (const CheckedMatch& m : matches) {
    const double turn = WrapToPi(m.match.frame.yaw - at.yaw);
    if ((m.match.frame.origin.head<2>() - at.origin.head<2>()).norm() <= params.chain_follow &&
        std::abs(turn) <= params.chain_follow_yaw) {
      return true;
    }
  }
  return false;
}

// Chained placement (Algorithm2Params::chain): from each step's first match, and from every
// match chained from one, its recorded neighbours placed by the same motion where no match of
// theirs follows on already and the checks pass there. Appends the matches to `found`. A
// neighbour's match that follows on already is not chained from in turn unless it is itself a
// first or a chained match (the search joins it; whether continuing from it helps is not yet
// measured). Sequential, in source order, breadth first: deterministic.
void ChainMatches(const std::vector<Pending>& pending,
                  const std::vector<std::optional<PreparedStep>>& prepared,
                  const Algorithm2Matcher& matcher,
                  std::vector<std::optional<StepMatches>>* found) {
  std::deque<std::pair<std::size_t, std::size_t>> work;  // (step, match)
  for (std::size_t i = 0; i < pending.size(); ++i) {
    if ((*found)[i].has_value() && !(*found)[i]->matches.empty()) work.emplace_back(i, 0);
  }
  while (!work.empty()) {
    const auto [i, k] = work.front();
    work.pop_front();
    const Match from = (*found)[i]->matches[k].match;
    for (const std::size_t n : {i - 1, i + 1}) {
      if (n >= pending.size() || !RecordedNeighbours(pending, i, n)) continue;
      if (!(*found)[n].has_value() || !prepared[n].has_value()) continue;
      StepMatches& there = *(*found)[n];
      const LocalFrame at = ChainedFrame(*prepared[n], from.motion);
      if (FollowsOn(there.matches, at, matcher.params())) continue;
      const LocalSearch s = matcher.Chain(*prepared[n], at, from.error);
      if (s.outcome == LocalSearch::Outcome::kModificationRefused) ++there.modification_refusals;
      if (s.outcome != LocalSearch::Outcome::kMatched) continue;
      if (s.match->modified) ++there.modified_matches;
      if (s.match->by_clearance) ++there.fallback_matches;
      ++there.chained_matches;
      there.matches.push_back(*s.match);
      work.emplace_back(n, there.matches.size() - 1);
    }
  }
}

StatusOr<TransferResult> TransferAlgorithm2(const std::vector<Pending>& pending,
                                            const Heightmap& target, const std::string& target_name,
                                            const PcaBasis& basis, const TransferOptions& options,
                                            int threads) {
  const Algorithm2Params& params = options.algorithm2;
  if (params.modify) TRAJLIB_RETURN_IF_ERROR(CheckModificationParams(options.modification));
  TRAJLIB_ASSIGN_OR_RETURN(Algorithm2Matcher matcher,
                           Algorithm2Matcher::Create(target, basis, params));
  TransferResult r;
  r.source_steps = pending.size();
  const PlacedSteps placed = PlaceSourceSteps(pending);
  matcher.Prepare(placed.yaws, threads);
  auto cancelled = [&](size_t done) {
    if (!options.progress || options.progress(done, pending.size())) return false;
    r.cancelled = true;
    r.trajectories.clear();
    return true;
  };
  if (cancelled(0)) return r;
  const std::optional<ModificationParams> modification =
      params.modify ? std::optional<ModificationParams>(options.modification) : std::nullopt;
  std::vector<std::optional<StepMatches>> found(pending.size());
  std::vector<std::optional<PreparedStep>> prepared(pending.size());
  // Fewer steps per batch than Algorithm 1's: a step's local searches take long.
  const size_t batch = 2 * static_cast<size_t>(threads);
  for (size_t begin = 0; begin < pending.size(); begin += batch) {
    const size_t end = std::min(pending.size(), begin + batch);
    Parallel(begin, end, threads, [&](size_t i) {
      if (!placed.steps[i].has_value()) return;
      const Pending& p = pending[i];
      const Heightmap& source = *p.source->terrain;
      StatusOr<PreparedStep> step = p.behaviour
                                        ? PrepareBehaviourStep(source, p.step, {}, modification)
                                        : PreparePlannerStep(source, p.start, p.planned);
      if (!step.ok()) return;
      found[i] = matcher.Match(*step);
      if (params.chain) prepared[i] = std::move(step).value();  // kept for ChainMatches
    });
    if (cancelled(end)) return r;
  }
  if (params.chain) ChainMatches(pending, prepared, matcher, &found);

  r.best_errors.assign(pending.size(), std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < pending.size(); ++i) {
    if (!found[i].has_value()) {
      ++r.unplaceable;
      continue;
    }
    const StepMatches& m = *found[i];
    r.refusals += m.modification_refusals;
    if (m.matches.empty()) {
      ++r.discarded;
      continue;
    }
    r.best_errors[i] = m.matches.front().match.error;
    for (size_t k = 0; k < m.matches.size(); ++k) {
      const CheckedMatch& c = m.matches[k];
      records::Trajectory t;
      if (c.modified && pending[i].behaviour) {
        StatusOr<BehaviourStep> modified =
            ModifiedBehaviour(pending[i].step, c.deltas, options.modification);
        if (!modified.ok()) {
          ++r.refusals;
          continue;
        }
        t = MovedTrajectory(pending[i], c.match, target_name, &*modified);
        ++r.modified;
      } else {
        t = MovedTrajectory(pending[i], c.match, target_name);
      }
      if (c.by_clearance) ++r.fallbacks;
      if (c.chained) ++r.chained;
      SetAlgorithm2(c, k, t.mutable_transfers(0));
      r.trajectories.push_back(std::move(t));
    }
  }
  return r;
}

}  // namespace

StatusOr<TransferResult> TransferLibraries(const std::vector<TransferSource>& sources,
                                           const Heightmap& target, const std::string& target_name,
                                           const PcaBasis& basis, const TransferOptions& options) {
  if (options.algorithm != 1 && options.algorithm != 2) {
    return Status::InvalidArgument("transfer: algorithm " + std::to_string(options.algorithm) +
                                   " (1 or 2)");
  }
  std::vector<Pending> pending;
  for (const TransferSource& src : sources) {
    if (src.terrain == nullptr || src.trajectories == nullptr) {
      return Status::InvalidArgument("transfer: library '" + src.library +
                                     "' comes without its terrain or trajectories");
    }
    for (const records::Trajectory& t : *src.trajectories) {
      const std::string where =
          "library '" + src.library + "' trajectory " + std::to_string(t.id());
      if (t.behaviours_size() > 0) {
        StatusOr<std::vector<BehaviourStep>> steps = TrajectoryBehaviours(t);
        if (!steps.ok()) return steps.status().WithContext(where);
        for (size_t i = 0; i < steps->size(); ++i) {
          Pending p{&src,
                    t.id(),
                    static_cast<uint32_t>(i),
                    (*steps)[i].start,
                    true,
                    std::move((*steps)[i]),
                    {}};
          pending.push_back(std::move(p));
        }
      } else {
        StatusOr<StoredSteps> steps = TrajectorySteps(t);
        if (!steps.ok()) return steps.status().WithContext(where);
        for (size_t i = 0; i < steps->steps.size(); ++i) {
          Pending p{&src,  t.id(), static_cast<uint32_t>(i), steps->stances[i],
                    false, {},     steps->steps[i]};
          pending.push_back(std::move(p));
        }
      }
    }
  }
  const int threads = options.threads > 0
                          ? options.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  if (options.algorithm == 2) {
    return TransferAlgorithm2(pending, target, target_name, basis, options, threads);
  }
  TRAJLIB_ASSIGN_OR_RETURN(TargetFeatures features,
                           TargetFeatures::Create(target, basis, options.match));
  TransferResult r;
  r.source_steps = pending.size();
  PlacedSteps placed = PlaceSourceSteps(pending);
  std::vector<std::optional<SourceStep>>& steps = placed.steps;
  features.Prepare(placed.yaws, threads);
  auto cancelled = [&](size_t done) {
    if (!options.progress || options.progress(done, pending.size())) return false;
    r.cancelled = true;
    r.trajectories.clear();
    return true;
  };
  if (cancelled(0)) return r;
  // Batches of steps matched in parallel (Best is thread-safe after Prepare), booked in order.
  std::vector<std::optional<Match>> matches(pending.size());
  r.best_errors.assign(pending.size(), std::numeric_limits<double>::infinity());
  const size_t batch = 8 * static_cast<size_t>(threads);
  for (size_t begin = 0; begin < pending.size(); begin += batch) {
    const size_t end = std::min(pending.size(), begin + batch);
    Parallel(begin, end, threads, [&](size_t i) {
      if (steps[i].has_value()) matches[i] = features.Best(*steps[i], &r.best_errors[i]);
    });
    for (size_t i = begin; i < end; ++i) {
      if (!steps[i].has_value()) {
        ++r.unplaceable;
      } else if (matches[i].has_value()) {
        r.trajectories.push_back(MovedTrajectory(pending[i], *matches[i], target_name));
      } else {
        ++r.discarded;
      }
    }
    if (cancelled(end)) return r;
  }
  return r;
}

}  // namespace trajlib::dog::transfer
