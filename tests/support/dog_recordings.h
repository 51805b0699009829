// Test support: synthetic LittleDog demonstration recordings.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"

namespace trajlib::testing {

/// Height (m) of the trunk frame at which the home pose's foot centres are one foot radius above
/// z = 0 (the feet resting on flat ground at height 0).
inline double HomeStandingHeight() {
  return dog::kFootRadius - dog::FootPosition(dog::kFL, dog::HomeAngles(dog::kFL)).z();
}

/// One row per entry of `contacts`, kRecordingPeriod apart from t = 0: the dog in the home pose
/// standing on flat ground at height 0, its trunk creeping along +x by 0.1 mm a row (so that
/// every row's foot positions differ) and FL's hip roll varied by up to 6e-5 rad, with the
/// given contact flags.
inline dog::Recording StandingRecording(
    const std::vector<std::array<bool, dog::kNumLegs>>& contacts) {
  dog::Recording r;
  r.terrain = "flat";
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    dog::RecordingRow row;
    row.t = static_cast<double>(i) * dog::kRecordingPeriod;
    row.trunk_position = {1e-4 * static_cast<double>(i), 0.0, HomeStandingHeight()};
    row.q = dog::HomeJointAngles();
    row.q[dog::JointIndex(dog::kFL, dog::kHipRoll)] += 1e-5 * static_cast<double>(i % 7);
    row.contact = contacts[i];
    r.rows.push_back(row);
  }
  return r;
}

/// `n` rows of the contact flags `c`.
inline void Append(std::vector<std::array<bool, dog::kNumLegs>>* contacts, std::size_t n,
                   std::array<bool, dog::kNumLegs> c) {
  contacts->insert(contacts->end(), n, c);
}

/// Contact flags with `leg` in the air and the others down.
inline std::array<bool, dog::kNumLegs> Lifted(dog::Leg leg) {
  std::array<bool, dog::kNumLegs> c{true, true, true, true};
  c[leg] = false;
  return c;
}

inline constexpr std::array<bool, dog::kNumLegs> kAllDown{true, true, true, true};

}  // namespace trajlib::testing
