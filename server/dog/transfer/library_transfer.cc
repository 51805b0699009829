// Transfer of whole libraries (see library_transfer.h).
#include "server/dog/transfer/library_transfer.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <optional>
#include <thread>
#include <utility>

#include "drivers/dog/behaviour_record.h"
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

records::Trajectory MovedTrajectory(const Pending& p, const Match& m,
                                    const std::string& target_name) {
  records::Trajectory t;
  if (p.behaviour) {
    const BehaviourStep moved = MoveBehaviour(p.step, m.motion, target_name);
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

}  // namespace

StatusOr<TransferResult> TransferLibraries(const std::vector<TransferSource>& sources,
                                           const Heightmap& target, const std::string& target_name,
                                           const PcaBasis& basis, const TransferOptions& options) {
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
  TRAJLIB_ASSIGN_OR_RETURN(TargetFeatures features,
                           TargetFeatures::Create(target, basis, options.match));
  TransferResult r;
  r.source_steps = pending.size();
  std::vector<std::optional<SourceStep>> steps(pending.size());
  std::vector<double> yaws;
  for (size_t i = 0; i < pending.size(); ++i) {
    StatusOr<SourceStep> step = MakeSourceStep(*pending[i].source->terrain, pending[i].start);
    if (!step.ok()) continue;
    yaws.push_back(step->frame.yaw);
    steps[i] = std::move(step).value();
  }
  const int threads = options.threads > 0
                          ? options.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  features.Prepare(yaws, threads);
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
    std::atomic<size_t> next{begin};
    auto work = [&]() {
      for (size_t i = next++; i < end; i = next++) {
        if (steps[i].has_value()) matches[i] = features.Best(*steps[i], &r.best_errors[i]);
      }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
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
