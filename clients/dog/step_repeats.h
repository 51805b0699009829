// The repeat rules of the step library (thesis 3.4.2) for one run: which library steps are
// slowed down, which get a penalty, and which get the robot nowhere so that the client plans.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <tuple>

#include "drivers/dog/stance.h"

namespace trajlib::dog {

struct StepRepeatParams {
  /// A step taken again while it is among the last `recent_steps` taken is slowed down.
  int recent_steps = 4;
  /// A step taken more than `max_repeats` times in one run gets a penalty (its second best is
  /// taken from there next time); offered once more after that, it is refused as stuck.
  int max_repeats = 2;
  /// A step that moves its foot less than this (m) is refused unless it is the next step of the
  /// plan being followed (a step in place).
  double min_move = 0.005;
};

/// What taking a step means for 3.4.2.
struct StepRepeatDecision {
  bool slow = false;      ///< taken again among the last few: execute it slowly
  bool penalize = false;  ///< taken more than max_repeats times: ask the server for a penalty
  int skipped = 0;        ///< steps of the followed plan jumped over (3.4.3)
};

/// One run's bookkeeping. A step is its leg and its foothold to 1 cm, whichever plan it came
/// from: plans made from nearby stances share footholds (the planner's lattice is 2 cm), and a
/// foothold the foot cannot reach stays unreachable when another plan's step asks for it. Plain
/// value type; not thread-safe.
class StepRepeats {
 public:
  explicit StepRepeats(const StepRepeatParams& params = {});

  /// Why the library step `step` (segment `segment`) would get the robot standing at `stance`
  /// nowhere; empty when it would not. Refused: a step already penalised for being taken too
  /// often (its second best, from another plan, asks for the same foothold: the foot is stuck),
  /// and one that leaves its foot where it is unless it follows the last step taken in the same
  /// plan (after a plan that ended short of the goal, the nearest step is its last one again,
  /// or the one before).
  std::string Refusal(const Step& step, uint64_t segment, const Stance& stance) const;

  /// Records that `step` (library segment `segment`) is taken. Segment 0 (a step of a plan that
  /// is not in the library) is neither counted, slowed, penalised nor followed.
  StepRepeatDecision Take(const Step& step, uint64_t segment);

  /// How often `step` (its leg and foothold) was taken from the library in this run.
  int Count(const Step& step) const;

 private:
  using Key = std::tuple<int, long, long>;
  static Key KeyOf(const Step& step);

  StepRepeatParams p_;
  std::deque<Key> recent_;
  std::map<Key, int> taken_;
  uint64_t previous_ = 0;  // the last library segment taken
};

}  // namespace trajlib::dog
