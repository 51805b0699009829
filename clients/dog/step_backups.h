// Backing up a LittleDog run when the footstep planner finds no plan from where the robot
// stands: the last step is undone (its foot goes back to the foothold it came from) and the
// planner is asked again from the stance before it. The thesis's robot had no such rule; ours
// needs one because library steps taken from stances other than the ones they were planned
// from can leave a stance the planner, with its margins, cannot step on from (seen in
// exp-dog-table31; see tests/experiments/RESULTS.md).
#pragma once

#include <optional>
#include <utility>
#include <vector>

#include "drivers/dog/stance.h"

namespace trajlib::dog {

/// One run's record of the steps taken, for undoing them. Plain value type; not thread-safe.
class StepBackups {
 public:
  /// At most `max_in_row` steps are undone in a row (0: never).
  explicit StepBackups(int max_in_row = 2) : max_in_row_(max_in_row) {}

  /// A step was taken (not a back-up): `leg`'s foot moved from `from`. Resets the count in a row.
  void Took(Leg leg, const Eigen::Vector3d& from);
  /// The step that undoes the last one taken, from the measured stance: its leg from where that
  /// foot is now back to where it came from. None when nothing is left to undo or max_in_row
  /// back-ups were just made.
  std::optional<Step> Next(const Stance& measured) const;
  /// The step Next returned was executed: it is no longer there to undo.
  void BackedUp();

  int in_row() const { return in_row_; }
  int total() const { return total_; }

 private:
  int max_in_row_;
  int in_row_ = 0;
  int total_ = 0;
  std::vector<std::pair<Leg, Eigen::Vector3d>> taken_;
};

}  // namespace trajlib::dog
