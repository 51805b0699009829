// Transfer of whole libraries (see library_transfer.h).
#include "server/dog/transfer/library_transfer.h"

#include <limits>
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
  r.best_errors.reserve(pending.size());
  for (size_t i = 0; i < pending.size(); ++i) {
    const Pending& p = pending[i];
    StatusOr<SourceStep> step = MakeSourceStep(*p.source->terrain, p.start);
    if (!step.ok()) {
      ++r.unplaceable;
      r.best_errors.push_back(std::numeric_limits<double>::infinity());
    } else {
      double error = 0;
      const std::optional<Match> m = features.Best(*step, &error);
      r.best_errors.push_back(error);
      if (m.has_value()) {
        r.trajectories.push_back(MovedTrajectory(p, *m, target_name));
      } else {
        ++r.discarded;
      }
    }
    if (options.progress && !options.progress(i + 1, pending.size())) {
      r.cancelled = true;
      r.trajectories.clear();
      return r;
    }
  }
  return r;
}

}  // namespace trajlib::dog::transfer
