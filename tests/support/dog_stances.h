// Test support: hand-made LittleDog stances.
#pragma once

#include "drivers/dog/model.h"
#include "drivers/dog/stance.h"

namespace trajlib::testing {

/// The four feet on the corners of a rectangle centred on the origin: front feet at
/// +half_length, left feet at +half_width, all at height z.
inline dog::Stance RectangleStance(double half_length, double half_width, double z = 0) {
  dog::Stance s;
  for (dog::Leg leg : dog::kAllLegs) {
    s.set_foot(leg, {half_length * dog::FrontSign(leg), half_width * dog::LeftSign(leg), z});
  }
  return s;
}

}  // namespace trajlib::testing
