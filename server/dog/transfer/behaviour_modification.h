// Algorithm 2's behaviour modification (thesis 4.5.1): every stance foot of a demonstrated step
// may move up or down by a bounded delta, chosen to minimise the foot error at a candidate
// frame; the deltas are interpolated in time by 1-D cubic splines from lift-off to touch-down and
// the new joint angles come from inverse kinematics of the shifted foot trajectories.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "idl/status.h"
#include "server/dog/transfer/foot_check.h"
#include "server/dog/transfer/local_frame.h"

namespace trajlib::dog::transfer {

/// How far a step may be modified. The thesis gives no values; chosen here
/// (server/dog/transfer/README.md).
struct ModificationParams {
  /// The largest |delta| (m) by which a stance may move: 3 cm, three times the foot check's
  /// threshold (a foot raised or lowered by it stays well within the legs' reach from the home
  /// pose, and the trunk's clearance over the ground is about 8 cm). > 0, finite.
  double max_delta = 0.03;
  /// Deltas are multiples of this (m): 5 mm, half the foot check's threshold, so that rounding
  /// costs a foot at most 2.5 mm. The swept-volume cache is keyed by these multiples.
  /// > 0, at most max_delta.
  double delta_step = 0.005;
};

/// kInvalidArgument unless 0 < delta_step <= max_delta and both are finite.
Status CheckModificationParams(const ModificationParams& params);

/// The deltas' integer range: delta_step · k for |k| <= MaxDeltaSteps(params).
int MaxDeltaSteps(const ModificationParams& params);

/// One stance of a step: a stretch of rows [first_row, last_row] in which a leg's debounced
/// contact holds (as BehaviourFootPoints finds them).
struct StanceSpan {
  Leg leg = kFL;
  std::size_t first_row = 0;  ///< touch-down (row 0: the foot was put down before the step)
  std::size_t last_row = 0;   ///< lift-off (the last row: it lifts in a later step)
};

/// The stances of `step` in BehaviourFootPoints' order (legs in leg order, stances in time
/// order): stance k gives foot points 2k (touch-down) and 2k + 1 (lift-off). Empty for no rows.
/// Pure.
std::vector<StanceSpan> StepStances(const BehaviourStep& step);

/// A leg's stance-to-stance segment: rows [begin, end) of the step, from the touch-down of the
/// stance it leaves (`before`; row 0 when the leg has no stance before, then `before` is −1) to
/// the row before the touch-down of the stance it lands in (`after`; the step's last row
/// included when there is none, −1). Its delta is the leaving stance's up to `lift` (that
/// stance's lift-off; row 0 when before is −1), the landing stance's from `touch` (its
/// touch-down; the step's last row when after is −1), and a cubic in between. A stance outside
/// the step (−1) has delta 0.
struct LegSegment {
  Leg leg = kFL;
  std::size_t begin = 0, end = 0;
  std::size_t lift = 0, touch = 0;
  int before = -1, after = -1;  ///< stance indices (StepStances), −1 outside the step
};

/// Every leg's segments, in leg order, in time order: m + 1 per leg with m stances (the first
/// empty when the leg stands at row 0), together covering each leg's rows [0, rows) once.
std::vector<LegSegment> LegSegments(const std::vector<StanceSpan>& stances, std::size_t rows);

/// The delta (m) at row r of `segment` (begin <= r < end) leaving delta `a` and landing in `b`:
/// a up to the lift row, b from the touch row, and in between the cubic spline through the two
/// with zero slope at both ends, a + (b − a)(3s² − 2s³), s the fraction of the time
/// (RecordingRow::t) from lift to touch (of the row count when the times do not increase).
/// Continuous and once continuously differentiable with the constant stance deltas. Pure.
double SegmentDelta(const LegSegment& segment, const std::vector<RecordingRow>& rows, std::size_t r,
                    double a, double b);

/// The deltas (m) of every leg at every row (rows × 4, leg order) for per-stance `deltas`
/// (StepStances order; a leg's delta is 0 outside its stances and the swings between them and
/// the step's ends). kInvalidArgument for a count other than stances.size(). Pure.
StatusOr<std::vector<Eigen::Vector4d>> RowDeltas(const std::vector<StanceSpan>& stances,
                                                 const std::vector<RecordingRow>& rows,
                                                 const std::vector<double>& deltas);

/// The joint angles of `leg` at `row` with its foot centre moved by `delta` (m) along the world
/// z (the trunk pose unchanged): the foot's trunk-frame position by forward kinematics of the
/// recorded angles, shifted, and back through inverse kinematics on the recorded angles' knee
/// branch. The recorded angles themselves for delta == 0. kFailedPrecondition naming the row
/// (`row_index`, for the message) and the leg when the shifted foot is out of reach or beyond
/// the joint limits. Pure.
StatusOr<Eigen::Vector3d> ShiftedLegAngles(const RecordingRow& row, std::size_t row_index, Leg leg,
                                           double delta);

/// The rows of `step` modified by per-stance `deltas` (m, StepStances order): every leg's
/// angles ShiftedLegAngles by its RowDeltas; trunk poses, times and contact flags kept.
/// kInvalidArgument for a wrong count or a |delta| beyond params.max_delta (+1 nm); the first
/// inverse-kinematics failure (row and leg) as ShiftedLegAngles. Pure.
StatusOr<std::vector<RecordingRow>> ModifyRows(const BehaviourStep& step,
                                               const std::vector<StanceSpan>& stances,
                                               const std::vector<double>& deltas,
                                               const ModificationParams& params);

/// The deltas chosen for one candidate frame.
struct DeltaChoice {
  /// Per stance (StepStances order): the delta in multiples of delta_step, |k| <= MaxDeltaSteps.
  std::vector<int> steps;
  /// The same in m.
  std::vector<double> deltas;
  /// The foot check the modified step is expected to meet at the candidate (EvaluateFeet of the
  /// foot points each raised by its stance's delta): offset, error, largest change.
  FootEvaluation expected;
  /// True when some stance wanted more than the bound (its delta was clamped).
  bool clamped = false;
};

/// The stance deltas that minimise the foot error of `points` (BehaviourFootPoints of a step
/// whose StepStances are `stance_count`, so 2 · stance_count points) with the frame at
/// `candidate` (origin z: the step's own height) on `target`. A stance's touch-down and
/// lift-off move together: with c the points' height changes there (EvaluateFeet), a stance k
/// would need −(its mean change + o) for a common vertical offset o of the step. o is the
/// median of the stances' needs clamped into the offsets that keep every need within the bound
/// (the smallest modification with the least error: the remaining error is only each stance's
/// touch-down/lift-off difference); when no offset does, the offset minimising the error
/// with every delta clamped to the bound. Deltas are then rounded to delta_step and clamped.
/// kInvalidArgument for a point count other than 2 · stance_count or bad params. Pure.
StatusOr<DeltaChoice> ChooseDeltas(const std::vector<FootPoint>& points, std::size_t stance_count,
                                   const Heightmap& target, const LocalFrame& candidate,
                                   const ModificationParams& params);

}  // namespace trajlib::dog::transfer
