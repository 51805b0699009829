// The safety monitor of thesis 3.4.1: before a step, is its support triangle (and the next
// one's) large enough, and are the diagonal feet close enough at its end?
#pragma once

#include <string>
#include <string_view>

#include "drivers/dog/stance.h"

namespace trajlib::dog {

/// The limits of 3.4.1. The thesis's numbers are the defaults.
struct SafetyLimits {
  /// Smallest in-circle radius (m) of the three stance feet, for the step and for the probable
  /// step after it (3.4.1: 4 cm).
  double min_inradius = 0.04;
  /// Largest distance (m) of the diagonal feet at the end of the step (3.4.1: 36 cm).
  double max_diagonal = 0.36;
};

/// Why a step was judged unsafe; kSafe when it was not.
enum class SafetyReason {
  kSafe,
  kInvalid,           ///< a non-finite coordinate in the stance or the step
  kSmallSupport,      ///< the in-circle of the step's three stance feet is below the limit
  kSmallNextSupport,  ///< ... that of the probable next step (after this one) is
  kWideDiagonal,      ///< the flight foot ends too far from its diagonal partner
};

/// "safe", "invalid", "small-support", "small-next-support", "wide-diagonal".
std::string_view SafetyReasonName(SafetyReason reason);

/// The monitor's verdict with the numbers it was based on (for logs). Of several violations
/// `reason` names the first in the order kSmallSupport, kSmallNextSupport, kWideDiagonal; the
/// numbers are always all filled in (NaN for an invalid input).
struct SafetyVerdict {
  SafetyReason reason = SafetyReason::kSafe;
  Leg flight = kFL;          ///< the leg of the step checked
  Leg next_flight = kHR;     ///< the probable next flight leg (NextInCrawl(flight))
  double inradius = 0;       ///< m, stance feet of this step, before it (flight foot lifted)
  double next_inradius = 0;  ///< m, stance feet of the next step, after this one
  double diagonal = 0;       ///< m, flight foot to its diagonal partner after the step (3-D)

  bool safe() const { return reason == SafetyReason::kSafe; }
  /// "safe: FL inradius 0.0520 m, next (HR) 0.0470 m, diagonal 0.2810 m" or "unsafe
  /// (small-support):
  /// ..." — one line for logs and error replies.
  std::string ToString() const;
};

/// Judges `step` from `stance` (3.4.1). The stance feet of the step are the three feet other
/// than step.leg in `stance`; the probable next step is the next leg in the crawl order
/// (NextInCrawl), taken from the stance after `step` (Apply(stance, step)); the diagonal is
/// step.to to the foot diagonally opposite step.leg. The in-circles are measured in the
/// horizontal plane, where static stability is decided; the diagonal is the 3-D distance
/// (the leg stretch that the 36 cm stands for). step.from is not consulted: the stance says
/// where the foot is. Pure and thread-safe.
SafetyVerdict CheckStep(const Stance& stance, const Step& step, const SafetyLimits& limits = {});

}  // namespace trajlib::dog
