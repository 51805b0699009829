// Cutting a demonstration into steps (see segmentation.h).
#include "drivers/dog/segmentation.h"

#include <algorithm>

namespace trajlib::dog {
namespace {

bool AllDown(const std::array<bool, kNumLegs>& c) {
  return std::all_of(c.begin(), c.end(), [](bool b) { return b; });
}

BehaviourStep MakeStep(const Recording& recording, std::string_view name,
                       const std::vector<std::array<bool, kNumLegs>>& contact, std::size_t first,
                       std::size_t end) {
  BehaviourStep step;
  step.recording = std::string(name);
  step.terrain = recording.terrain;
  step.first_row = first;
  step.end_row = end;
  step.rows.assign(recording.rows.begin() + static_cast<std::ptrdiff_t>(first),
                   recording.rows.begin() + static_cast<std::ptrdiff_t>(end));
  step.stance = contact[first];
  for (std::size_t i = first; i < end; ++i) {
    for (int leg = 0; leg < kNumLegs; ++leg)
      step.moving[leg] = step.moving[leg] || !contact[i][leg];
  }
  step.start = Stance(FootCentres(recording.rows[first]));
  step.end = Stance(FootCentres(recording.rows[end - 1]));
  return step;
}

}  // namespace

std::vector<std::array<bool, kNumLegs>> DebouncedContacts(const std::vector<RecordingRow>& rows,
                                                          int touchdown_hold, int lift_off_hold) {
  const std::size_t n = rows.size();
  const std::size_t down_hold = static_cast<std::size_t>(std::max(1, touchdown_hold));
  const std::size_t up_hold = static_cast<std::size_t>(std::max(1, lift_off_hold));
  std::vector<std::array<bool, kNumLegs>> out(n);
  std::vector<char> lifts(n + 1);  // lifts[i]: a lift-off run (up_hold rows without contact) at i
  for (int leg = 0; leg < kNumLegs; ++leg) {
    std::size_t run = 0;  // rows without contact from i on
    for (std::size_t i = n; i-- > 0;) {
      run = rows[i].contact[leg] ? 0 : run + 1;
      lifts[i] = run >= up_hold;
    }
    lifts[n] = 0;
    bool down = !lifts[0];
    for (std::size_t i = 0; i < n; ++i) {
      if (down && lifts[i]) {
        down = false;
      } else if (!down && rows[i].contact[leg]) {
        bool holds = true;
        for (std::size_t k = i + 1; k <= std::min(i + down_hold, n) && holds; ++k) {
          holds = !lifts[k];
        }
        down = holds;
      }
      out[i][leg] = down;
    }
  }
  return out;
}

StatusOr<Segmentation> Segment(const Recording& recording, std::string_view name,
                               const SegmentOptions& options) {
  const std::size_t n = recording.rows.size();
  if (n == 0) return Status::InvalidArgument("the recording has no rows");
  const std::vector<std::array<bool, kNumLegs>> contact =
      DebouncedContacts(recording.rows, options.touchdown_hold, options.lift_off_hold);

  // The first row on four feet, and the touchdowns after it.
  std::size_t first = 0;
  while (first < n && !AllDown(contact[first])) ++first;
  std::vector<std::size_t> touchdowns;
  for (std::size_t i = first + 1; i < n; ++i) {
    if (!AllDown(contact[i])) continue;
    for (int leg = 0; leg < kNumLegs; ++leg) {
      if (!contact[i - 1][leg]) {
        touchdowns.push_back(i);
        break;
      }
    }
  }
  if (touchdowns.empty()) {
    return Status::InvalidArgument(
        "no touchdown: no foot lifts and lands again with the dog on four feet (contact "
        "debounced over " +
        std::to_string(std::max(1, options.touchdown_hold)) + " periods down, " +
        std::to_string(std::max(1, options.lift_off_hold)) + " periods up)");
  }

  Segmentation out;
  out.touchdowns = static_cast<int>(touchdowns.size());
  if (options.whole) {
    out.steps.push_back(MakeStep(recording, name, contact, 0, n));
    return out;
  }
  out.lead_in_rows = first;
  out.tail_rows = n - 1 - touchdowns.back();
  std::size_t begin = first;
  for (std::size_t td : touchdowns) {
    out.steps.push_back(MakeStep(recording, name, contact, begin, td + 1));
    begin = td;
  }
  return out;
}

}  // namespace trajlib::dog
