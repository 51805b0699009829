// The marble maze simulator of thesis 1.2.1: a sliding block with friction, swept collisions
// with restitution, holes and the goal; also the model the planners plan with.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <vector>

#include "drivers/maze/layout.h"

namespace trajlib::maze {

/// Marble state (x, y, dx, dy) in m and m/s.
struct MazeState {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
};

/// Physical constants and the noise model. Defaults are the thesis's where it gives them
/// (mass, restitution, control period) and documented choices where it does not.
struct SimParams {
  double mass = 0.0084;        ///< kg (thesis 1.2.1, 3.3.2)
  double period = 1.0 / 30.0;  ///< control period, s
  int substeps = 4;            ///< integration steps per period
  double restitution = 0.7;    ///< normal velocity after a wall hit, as a fraction (1.2.1)
  /// Coulomb friction coefficient of the sliding block: the friction force is
  /// friction * mass * g against the velocity. 0.02 is the rolling resistance of a hard ball
  /// on a wooden board (0.01-0.03); an untouched marble at 0.1 m/s stops after 2.5 cm.
  double friction = 0.02;
  double gravity = 9.81;  ///< m/s^2
  /// Gaussian force noise: standard deviation per axis of `noise * speed` N (N per m/s),
  /// added to the applied force once per period (1.2.1: "scaled by the speed of the marble").
  double noise = 0.0;
};

enum class MazeEvent {
  kNone,  ///< still on the board
  kHole,  ///< its centre entered a hole: the trial is lost
  kGoal,  ///< its centre entered the goal zone
};

struct StepResult {
  MazeState state;  ///< where the marble is at the end of the period, or where the event happened
  MazeEvent event = MazeEvent::kNone;
  int hole = -1;      ///< index of the hole it fell into
  int wall_hits = 0;  ///< collisions during the period
};

/// Numbers per observed transition of the marble (model update, thesis 3.3.2): state (x, y, dx,
/// dy), action (fx, fy), state one period later (x', y', dx', dy'), in that order. The client,
/// the wire, the store and the server's UpdatedModel use this layout.
inline constexpr int kObservationWidth = 10;

/// A one-period model of the marble on one layout: what the planners plan with. The noiseless
/// MazeSimulator is one; server/maze/updated_model.h corrects it with observed state changes
/// (thesis 3.3.2, model update). Step must be deterministic, and safe to call from several
/// threads at once.
class MazeModel {
 public:
  virtual ~MazeModel() = default;

  /// Advances `state` by one period under `force` (N, per axis), without noise.
  virtual StepResult Step(const MazeState& state, const Eigen::Vector2d& force) const = 0;
  virtual const Layout& layout() const = 0;
  /// The control period, s.
  virtual double period() const = 0;
  /// The largest distance a marble starting at rest covers in one period under `max_force`
  /// (friction included), for the A* heuristic's steps-to-go estimate.
  virtual double MaxDistancePerPeriod(double max_force, double speed) const = 0;

 protected:
  // Copyable through the implementations only (the simulator is a value type).
  MazeModel() = default;
  MazeModel(const MazeModel&) = default;
  MazeModel& operator=(const MazeModel&) = default;
};

/// Simulates one marble on one layout. Collisions are found by intersecting the marble's swept
/// path (per integration step, the chord from its position before to its position after) with
/// every wall inflated by Layout::ContactDistance, so no speed can tunnel through a wall; at a hit
/// the velocity's normal component is negated and scaled by the restitution, friction is
/// recomputed and the rest of the step is simulated. The marble falls when its centre's path
/// enters a hole, and reaches the goal when it enters the goal zone.
///
/// Step is const and deterministic for a given noise generator: the planner uses one simulator
/// from several threads, each with its own generator (or none, for the noiseless model).
class MazeSimulator : public MazeModel {
 public:
  MazeSimulator(const Layout& layout, const SimParams& params);

  /// Advances `state` by one period under `force` (N, per axis). `noise_rng` draws the force
  /// noise when params().noise > 0; nullptr simulates without noise.
  StepResult Step(const MazeState& state, const Eigen::Vector2d& force,
                  std::mt19937_64* noise_rng) const;
  /// The model's step: Step(state, force, nullptr), without noise.
  StepResult Step(const MazeState& state, const Eigen::Vector2d& force) const override {
    return Step(state, force, nullptr);
  }

  const Layout& layout() const override { return layout_; }
  const SimParams& params() const { return params_; }
  double period() const override { return params_.period; }
  double MaxDistancePerPeriod(double max_force, double speed) const override;

 private:
  struct Segment {
    Eigen::Vector2d a, b;
    double contact;          // Layout::ContactDistance of this wall
    Eigen::Vector2d lo, hi;  // bounding box inflated by the contact distance
  };
  /// Moves from p over displacement d (one chord); returns the earliest fraction in [0, 1] at
  /// which it touches a wall and that wall's outward normal, or 2 when it touches none.
  double FirstContact(const Eigen::Vector2d& p, const Eigen::Vector2d& d,
                      Eigen::Vector2d* normal) const;
  /// Earliest fraction in [0, limit] at which the chord's point enters a circle, or 2.
  static double EnterCircle(const Eigen::Vector2d& p, const Eigen::Vector2d& d,
                            const Eigen::Vector2d& c, double r, double limit);
  /// Pushes a position that drifted into a wall's contact zone back out.
  void Depenetrate(Eigen::Vector2d* p, Eigen::Vector2d* v) const;

  Layout layout_;
  SimParams params_;
  std::vector<Segment> walls_;
};

/// What a robot-side client runs against: the simulator here, the MuJoCo hardware stand-in
/// later. Not thread-safe: one client loop drives one driver.
class MazeDriver {
 public:
  MazeDriver() = default;
  MazeDriver(const MazeDriver&) = delete;
  MazeDriver& operator=(const MazeDriver&) = delete;
  virtual ~MazeDriver() = default;

  /// Puts the marble at `state` (normally the layout's start, at rest) and returns what the
  /// sensors report.
  virtual MazeState Reset(const MazeState& state) = 0;
  /// Applies `force` for one control period; returns the observed state and any event.
  virtual StepResult Step(const Eigen::Vector2d& force) = 0;
  /// The control period, s.
  virtual double period() const = 0;
};

/// The simulator as a driver: the state is observed exactly; force noise from a seeded
/// generator.
class SimulatorDriver final : public MazeDriver {
 public:
  SimulatorDriver(const Layout& layout, const SimParams& params, uint64_t seed);
  MazeState Reset(const MazeState& state) override;
  StepResult Step(const Eigen::Vector2d& force) override;
  double period() const override { return sim_.params().period; }
  const MazeSimulator& simulator() const { return sim_; }

 private:
  MazeSimulator sim_;
  MazeState state_;
  std::mt19937_64 rng_;
};

}  // namespace trajlib::maze
