// Algorithm 2's behaviour modification (see behaviour_modification.h).
#include "server/dog/transfer/behaviour_modification.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog::transfer {

Status CheckModificationParams(const ModificationParams& p) {
  if (!(p.delta_step > 0) || !(p.delta_step <= p.max_delta) || !std::isfinite(p.max_delta)) {
    return Status::InvalidArgument(
        "modification parameters: need 0 < delta_step <= max_delta, finite");
  }
  return Status::Ok();
}

int MaxDeltaSteps(const ModificationParams& p) {
  return static_cast<int>(std::floor(p.max_delta / p.delta_step + 1e-9));
}

std::vector<StanceSpan> StepStances(const BehaviourStep& step) {
  std::vector<StanceSpan> out;
  if (step.rows.empty()) return out;
  const std::vector<std::array<bool, kNumLegs>> contact =
      DebouncedContacts(step.rows, kTouchdownHoldPeriods, kLiftOffHoldPeriods);
  const std::size_t n = step.rows.size();
  for (Leg leg : kAllLegs) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!contact[i][leg]) continue;
      std::size_t last = i;
      while (last + 1 < n && contact[last + 1][leg]) ++last;
      out.push_back({leg, i, last});
      i = last;
    }
  }
  return out;
}

std::vector<LegSegment> LegSegments(const std::vector<StanceSpan>& stances, std::size_t rows) {
  std::vector<LegSegment> out;
  if (rows == 0) return out;
  for (Leg leg : kAllLegs) {
    std::vector<int> mine;
    for (std::size_t k = 0; k < stances.size(); ++k) {
      if (stances[k].leg == leg) mine.push_back(static_cast<int>(k));
    }
    const std::size_t m = mine.size();
    for (std::size_t j = 0; j <= m; ++j) {
      LegSegment s;
      s.leg = leg;
      s.before = j == 0 ? -1 : mine[j - 1];
      s.after = j < m ? mine[j] : -1;
      s.begin = j == 0 ? 0 : stances[static_cast<std::size_t>(s.before)].first_row;
      s.end = j < m ? stances[static_cast<std::size_t>(s.after)].first_row : rows;
      s.lift = j == 0 ? 0 : stances[static_cast<std::size_t>(s.before)].last_row;
      s.touch = j < m ? stances[static_cast<std::size_t>(s.after)].first_row : rows - 1;
      out.push_back(s);
    }
  }
  return out;
}

double SegmentDelta(const LegSegment& segment, const std::vector<RecordingRow>& rows, std::size_t r,
                    double a, double b) {
  if (r <= segment.lift) return a;
  if (r >= segment.touch) return b;
  const double span = rows[segment.touch].t - rows[segment.lift].t;
  const double s = span > 0 ? (rows[r].t - rows[segment.lift].t) / span
                            : static_cast<double>(r - segment.lift) /
                                  static_cast<double>(segment.touch - segment.lift);
  const double u = std::clamp(s, 0.0, 1.0);
  return a + (b - a) * u * u * (3 - 2 * u);
}

StatusOr<std::vector<Eigen::Vector4d>> RowDeltas(const std::vector<StanceSpan>& stances,
                                                 const std::vector<RecordingRow>& rows,
                                                 const std::vector<double>& deltas) {
  if (deltas.size() != stances.size()) {
    return Status::InvalidArgument("modification: " + std::to_string(deltas.size()) +
                                   " deltas for " + std::to_string(stances.size()) + " stances");
  }
  std::vector<Eigen::Vector4d> out(rows.size(), Eigen::Vector4d::Zero());
  for (const LegSegment& s : LegSegments(stances, rows.size())) {
    const double a = s.before < 0 ? 0.0 : deltas[static_cast<std::size_t>(s.before)];
    const double b = s.after < 0 ? 0.0 : deltas[static_cast<std::size_t>(s.after)];
    for (std::size_t r = s.begin; r < s.end; ++r) out[r][s.leg] = SegmentDelta(s, rows, r, a, b);
  }
  return out;
}

StatusOr<Eigen::Vector3d> ShiftedLegAngles(const RecordingRow& row, std::size_t row_index, Leg leg,
                                           double delta) {
  const Eigen::Vector3d q = row.q.segment<3>(JointIndex(leg, kHipRoll));
  if (delta == 0) return q;
  const Eigen::Isometry3d trunk = TrunkPose(row);
  const Eigen::Vector3d foot =
      FootPosition(leg, q) + trunk.linear().transpose() * Eigen::Vector3d(0, 0, delta);
  Eigen::Vector3d out;
  if (SolveInverseKinematics(leg, foot, BranchOf(leg, q.z()), &out)) return out;
  const StatusOr<Eigen::Vector3d> why = InverseKinematics(leg, foot, BranchOf(leg, q.z()));
  return Status::FailedPrecondition(
      "modification: row " + std::to_string(row_index) + ", leg " + std::string(LegName(leg)) +
      ": the foot moved by " + std::to_string(delta) + " m is out of reach" +
      (why.ok() ? std::string() : " (" + why.status().message() + ")"));
}

StatusOr<std::vector<RecordingRow>> ModifyRows(const BehaviourStep& step,
                                               const std::vector<StanceSpan>& stances,
                                               const std::vector<double>& deltas,
                                               const ModificationParams& params) {
  TRAJLIB_RETURN_IF_ERROR(CheckModificationParams(params));
  for (std::size_t k = 0; k < deltas.size(); ++k) {
    if (!(std::abs(deltas[k]) <= params.max_delta + 1e-9)) {
      return Status::InvalidArgument("modification: stance " + std::to_string(k) + " (leg " +
                                     std::string(LegName(stances[k].leg)) + ") moves by " +
                                     std::to_string(deltas[k]) + " m, beyond the bound of " +
                                     std::to_string(params.max_delta) + " m");
    }
  }
  TRAJLIB_ASSIGN_OR_RETURN(const std::vector<Eigen::Vector4d> d,
                           RowDeltas(stances, step.rows, deltas));
  std::vector<RecordingRow> rows = step.rows;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (Leg leg : kAllLegs) {
      TRAJLIB_ASSIGN_OR_RETURN(const Eigen::Vector3d q,
                               ShiftedLegAngles(step.rows[r], r, leg, d[r][leg]));
      rows[r].q.segment<3>(JointIndex(leg, kHipRoll)) = q;
    }
  }
  return rows;
}

StatusOr<DeltaChoice> ChooseDeltas(const std::vector<FootPoint>& points, std::size_t stance_count,
                                   const Heightmap& target, const LocalFrame& candidate,
                                   const ModificationParams& params) {
  TRAJLIB_RETURN_IF_ERROR(CheckModificationParams(params));
  if (points.size() != 2 * stance_count) {
    return Status::InvalidArgument("modification: " + std::to_string(points.size()) +
                                   " foot points for " + std::to_string(stance_count) + " stances");
  }
  const double bound = params.max_delta;
  // The height change of every point at the candidate's own height, and each stance's need.
  const double c = std::cos(candidate.yaw), s = std::sin(candidate.yaw);
  std::vector<double> change(points.size()), need(stance_count);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const FootPoint& p = points[i];
    const double x = candidate.origin.x() + c * p.local.x() - s * p.local.y();
    const double y = candidate.origin.y() + s * p.local.x() + c * p.local.y();
    change[i] = (candidate.origin.z() + p.local.z() - target.Height(x, y)) - p.height;
  }
  for (std::size_t k = 0; k < stance_count; ++k)
    need[k] = -0.5 * (change[2 * k] + change[2 * k + 1]);

  DeltaChoice out;
  double offset = 0;
  if (stance_count > 0) {
    std::vector<double> sorted = need;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    const double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    const double lo = sorted.back() - bound, hi = sorted.front() + bound;
    if (lo <= hi) {
      offset = std::clamp(median, lo, hi);
    } else {
      // The error with every delta clamped is convex in the offset (per stance the square of a
      // dead zone): golden-section search.
      auto error = [&](double o) {
        double e = 0;
        for (double v : need) {
          const double excess = std::abs(v - o) - bound;
          if (excess > 0) e += excess * excess;
        }
        return e;
      };
      double a = sorted.front() - bound, b = sorted.back() + bound;
      const double g = 0.5 * (std::sqrt(5.0) - 1);
      for (int it = 0; it < 80; ++it) {
        const double x1 = b - g * (b - a), x2 = a + g * (b - a);
        if (error(x1) <= error(x2)) {
          b = x2;
        } else {
          a = x1;
        }
      }
      offset = 0.5 * (a + b);
    }
  }
  const int max_steps = MaxDeltaSteps(params);
  std::vector<FootPoint> moved = points;
  for (std::size_t k = 0; k < stance_count; ++k) {
    const double want = need[k] - offset;
    if (std::abs(want) > bound + 1e-9) out.clamped = true;
    const int steps =
        std::clamp(static_cast<int>(std::lround(want / params.delta_step)), -max_steps, max_steps);
    out.steps.push_back(steps);
    out.deltas.push_back(steps * params.delta_step);
    moved[2 * k].local.z() += out.deltas.back();
    moved[2 * k + 1].local.z() += out.deltas.back();
  }
  out.expected = EvaluateFeet(moved, target, candidate);
  return out;
}

}  // namespace trajlib::dog::transfer
