// The safety monitor of thesis 3.4.1 (see safety_monitor.h).
#include "drivers/dog/safety_monitor.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace trajlib::dog {

std::string_view SafetyReasonName(SafetyReason reason) {
  switch (reason) {
    case SafetyReason::kSafe:
      return "safe";
    case SafetyReason::kInvalid:
      return "invalid";
    case SafetyReason::kSmallSupport:
      return "small-support";
    case SafetyReason::kSmallNextSupport:
      return "small-next-support";
    case SafetyReason::kWideDiagonal:
      return "wide-diagonal";
  }
  return "unknown";
}

std::string SafetyVerdict::ToString() const {
  std::string out;
  if (safe()) {
    out.append("safe: ");
  } else {
    out.append("unsafe (");
    out.append(SafetyReasonName(reason));
    out.append("): ");
  }
  char buf[160];
  std::snprintf(buf, sizeof(buf), " inradius %.4f m, next (", inradius);
  out.append(LegName(flight));
  out.append(buf);
  out.append(LegName(next_flight));
  std::snprintf(buf, sizeof(buf), ") %.4f m, diagonal %.4f m", next_inradius, diagonal);
  out.append(buf);
  return out;
}

SafetyVerdict CheckStep(const Stance& stance, const Step& step, const SafetyLimits& limits) {
  SafetyVerdict v;
  v.flight = step.leg;
  v.next_flight = NextInCrawl(step.leg);
  if (!stance.IsFinite() || !step.to.allFinite()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    v.reason = SafetyReason::kInvalid;
    v.inradius = v.next_inradius = v.diagonal = nan;
    return v;
  }
  const Stance after = Apply(stance, step);
  v.inradius = InRadius(SupportTriangle(stance, v.flight));
  v.next_inradius = InRadius(SupportTriangle(after, v.next_flight));
  v.diagonal = DiagonalDistance(after, v.flight);
  if (v.inradius < limits.min_inradius) {
    v.reason = SafetyReason::kSmallSupport;
  } else if (v.next_inradius < limits.min_inradius) {
    v.reason = SafetyReason::kSmallNextSupport;
  } else if (v.diagonal > limits.max_diagonal) {
    v.reason = SafetyReason::kWideDiagonal;
  }
  return v;
}

}  // namespace trajlib::dog
