// Model update (thesis 3.3.2): the simulator corrected by observed (state, action, state change)
// triplets, found by nearest neighbour in state-action space.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "drivers/maze/simulator.h"
#include "idl/status.h"

namespace trajlib::maze {

/// The weighted state-action space of the look-up (3.3.2: "the weights for position and
/// velocity the same as for the policy look up ... the weight for the actions is 1e6. The cutoff
/// for switching over to the simulated model was a distance of 1").
struct ModelUpdateParams {
  double position_weight = 100;  ///< per m
  double velocity_weight = 10;   ///< per m/s
  double action_weight = 1e6;    ///< per N
  /// A stored triplet is used when its weighted Euclidean distance to (state, action) is at
  /// most this; beyond, the simulator steps.
  double cutoff = 1;
};

/// The simulator with a memory of observed state changes. Step finds the stored triplet nearest
/// to (state, force) in the weighted 6-D space (x, y, dx, dy, fx, fy) * weights; within the
/// cutoff it applies that triplet's state change (position and velocity deltas) to `state`,
/// otherwise it returns the simulator's step.
///
/// Events of a stored change: the marble moves along the chord from `state` to the new state.
/// If that chord touches a wall's contact zone (Layout::ContactDistance), the stored change is
/// not used and the simulator steps instead, since only the simulator knows how the bounce off
/// this wall goes (the observation was made elsewhere, within 1 cm). If the chord's centre
/// enters a hole, the step ends there with kHole; if it enters the goal zone, with kGoal, as in
/// the simulator.
///
/// With the 1e6 action weight and cutoff 1, only observations of (nearly, within 1 uN) the same
/// action count; the planner's actions lie on a grid of 3.5 mN, and the client applies those.
///
/// Immutable after Create except for the statistics counters; Step may run from several
/// threads at once. The simulator must outlive the model.
class UpdatedModel final : public MazeModel {
 public:
  UpdatedModel(const UpdatedModel&) = delete;
  UpdatedModel& operator=(const UpdatedModel&) = delete;
  ~UpdatedModel() override;

  /// `observations` holds kObservationWidth numbers per triplet. kInvalidArgument when its
  /// size is not a multiple of that, a number is not finite, or a weight or the cutoff is not
  /// positive and finite.
  static StatusOr<std::unique_ptr<UpdatedModel>> Create(const MazeSimulator* simulator,
                                                        std::span<const double> observations,
                                                        const ModelUpdateParams& params = {});

  StepResult Step(const MazeState& state, const Eigen::Vector2d& force) const override;
  const Layout& layout() const override { return simulator_->layout(); }
  double period() const override { return simulator_->period(); }
  double MaxDistancePerPeriod(double max_force, double speed) const override {
    return simulator_->MaxDistancePerPeriod(max_force, speed);
  }

  /// The index of the stored triplet nearest to (state, force) within the cutoff, or -1; its
  /// weighted distance in `*distance` when not null (infinity when there are none).
  int64_t Nearest(const MazeState& state, const Eigen::Vector2d& force,
                  double* distance = nullptr) const;

  /// Stored triplets.
  size_t size() const { return changes_.size(); }
  /// Steps answered from a stored change, and by the simulator, since Create.
  uint64_t observed_steps() const { return observed_steps_.load(std::memory_order_relaxed); }
  uint64_t simulated_steps() const { return simulated_steps_.load(std::memory_order_relaxed); }

 private:
  struct Index;
  struct Change {
    Eigen::Vector2d position, velocity;  // next state minus state
  };
  UpdatedModel(const MazeSimulator* simulator, const ModelUpdateParams& params);
  /// Whether the chord from `p` over `d` comes within contact distance of a wall.
  bool TouchesWall(const Eigen::Vector2d& p, const Eigen::Vector2d& d) const;

  const MazeSimulator* simulator_;
  ModelUpdateParams params_;
  std::vector<Wall> walls_;
  std::vector<double> points_;  // 6 weighted coordinates per triplet
  std::vector<Change> changes_;
  std::unique_ptr<Index> index_;
  mutable std::atomic<uint64_t> observed_steps_{0};
  mutable std::atomic<uint64_t> simulated_steps_{0};
};

}  // namespace trajlib::maze
