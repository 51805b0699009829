// The step library's repeat rules (see step_repeats.h).
#include "clients/dog/step_repeats.h"

#include <cmath>

#include "idl/plural.h"
#include "idl/segment_id.h"

namespace trajlib::dog {

StepRepeats::StepRepeats(const StepRepeatParams& params) : p_(params) {}

StepRepeats::Key StepRepeats::KeyOf(const Step& step) {
  return {static_cast<int>(step.leg), std::lround(step.to.x() / 0.01),
          std::lround(step.to.y() / 0.01)};
}

int StepRepeats::Count(const Step& step) const {
  const auto it = taken_.find(KeyOf(step));
  return it == taken_.end() ? 0 : it->second;
}

std::string StepRepeats::Refusal(const Step& step, uint64_t segment, const Stance& stance) const {
  const int count = Count(step);
  if (count > p_.max_repeats) {
    return "stuck: this foothold was taken " + Plural(count, "time");
  }
  const double move = (step.to.head<2>() - stance.foot_xy(step.leg)).norm();
  const bool follows = previous_ != 0 && segment != 0 &&
                       SegmentTrajectory(previous_) == SegmentTrajectory(segment) &&
                       SegmentIndex(segment) == SegmentIndex(previous_) + 1;
  if (move < p_.min_move && !follows) {
    return "no progress: the foot would move " + std::to_string(move) + " m";
  }
  return {};
}

StepRepeatDecision StepRepeats::Take(const Step& step, uint64_t segment) {
  StepRepeatDecision d;
  if (segment == 0) return d;
  const Key key = KeyOf(step);
  const int count = ++taken_[key];
  for (const Key& k : recent_) d.slow = d.slow || k == key;
  d.penalize = count > p_.max_repeats;
  if (previous_ != 0 && SegmentTrajectory(previous_) == SegmentTrajectory(segment) &&
      SegmentIndex(segment) > SegmentIndex(previous_) + 1) {
    d.skipped = static_cast<int>(SegmentIndex(segment) - SegmentIndex(previous_) - 1);
  }
  recent_.push_back(key);
  while (static_cast<int>(recent_.size()) > p_.recent_steps) recent_.pop_front();
  previous_ = segment;
  return d;
}

}  // namespace trajlib::dog
