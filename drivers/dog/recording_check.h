// The checks a demonstration recording (recording.h) must pass before it is segmented or
// stored: numbers, timing, quaternions, joint limits, and feet on their terrain.
#pragma once

#include <Eigen/Core>
#include <string>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/recording.h"
#include "idl/status.h"

namespace trajlib::dog {

// Every function here is pure and thread-safe.

/// How far (s) the time between two consecutive rows may be from kRecordingPeriod. The
/// simulator's rows are exact multiples of the period (to rounding, ~1e-15 s); 1 ms lets a
/// 100 Hz log whose stamps jitter by up to a tenth of a period through, and refuses a dropped
/// row (two periods) or another rate, since segmentation places its boundaries in rows.
inline constexpr double kRecordingPeriodTolerance = 0.001;

/// How far |q| of a trunk quaternion may be from 1. Motion capture reports unit quaternions;
/// written with 9 significant digits they stay within 1e-8. 1e-3 refuses what is not one (a
/// column swapped, a position typed as a quaternion); forward kinematics (TrunkPose) uses the
/// quaternion normalised.
inline constexpr double kQuaternionNormTolerance = 1e-3;

/// How far (rad) a recorded joint angle may lie outside model.h's limits. Recorded angles are
/// measured, not commanded: MuJoCo's joint limits are soft constraints and a servo pressed
/// against a limit passes it slightly (the simulator's crawl stayed within them); 0.02 rad (1.1
/// degrees) allows that and still refuses an angle the leg cannot take (or one in degrees).
inline constexpr double kRecordingJointTolerance = 0.02;

/// How far (m) a foot in contact may be above or below the terrain (FootGap), in any row; and how
/// far the feet in contact may be in all (the root mean square over every foot in contact in every
/// row). See CheckOnTerrain for the measurement.
inline constexpr double kOnTerrainTolerance = 0.04;
inline constexpr double kOnTerrainRmsTolerance = 0.006;

/// The column names of a recording, as the CSV header spells them (recording_csv.h):
/// t, x, y, z, qw, qx, qy, qz, FL_roll, FL_pitch, FL_knee, ..., HR_knee, FL_contact, ...,
/// HR_contact. `column` in [0, kRecordingColumns).
inline constexpr int kRecordingColumns = 1 + 7 + kNumJoints + kNumLegs;  // 24
std::string RecordingColumnName(int column);

/// Checks one row on its own and against the row before it (`previous`, nullptr for the first):
/// every number finite, t more than the previous t and kRecordingPeriod ± kRecordingPeriodTolerance
/// after it, |quaternion| within kQuaternionNormTolerance of 1, every joint angle within its
/// limits widened by kRecordingJointTolerance (kinematics.h CheckJointLimits).
/// kInvalidArgument whose message starts with the column name ("FL_knee: ...", "t: ...",
/// "qw..qz: ..."); the caller adds where the row is (a line or a row number).
Status CheckRecordingRow(const RecordingRow& row, const RecordingRow* previous);

/// CheckRecordingRow for every row, and at least one row. kInvalidArgument naming the first
/// bad row: "row 17 (t 0.17 s): FL_knee: ..." (rows counted from 0).
Status CheckRecording(const Recording& recording);

/// How far (m) the ball foot centred at `centre` is above `terrain` (negative: into it): the
/// least, over the centre and 24 points on three rings (0.5, 0.85 and 1 foot radius) under the
/// ball, of the ball's underside there minus the terrain height there. On flat ground it is the
/// centre's height minus kFootRadius; a foot resting on a rock's edge or a wall's top touches
/// beside the point under its centre, which this sees and the height under the centre does not.
double FootGap(const Heightmap& terrain, const Eigen::Vector3d& centre);

/// The feet in contact are on `terrain`. For every foot in contact in every row, its centre by
/// forward kinematics (FootCentres) lies within the terrain's covered rectangle and its gap
/// (FootGap) is within `tolerance`; and the root mean square of those gaps over all of them is
/// at most `rms_tolerance`.
/// kInvalidArgument naming the first bad row and foot ("row 212 (t 2.12 s): FL is in contact
/// 0.051 m above the terrain (tolerance 0.04 m)"), or for the RMS the row and foot of the
/// largest gap. A pose far off its terrain (a recording uploaded with another terrain, or
/// shifted) fails here. A recording with no foot in contact passes.
///
/// The tolerances: a ball foot on a slope touches beside the point under its centre, so its
/// bottom sits r (1 / cos(slope) − 1) above the height there (4 mm at 45 degrees), a foot
/// counts as in contact from a 0.1 N force on (MuJoCo lets it sink a little), and the heightmap
/// is bilinear between nodes while the simulator's heightfield has its own spacing, so a foot
/// on a rock's edge reads well above the map (FootGap looks beside the centre for that: a foot on
/// the 2 cm top of a jersey barrier read 4.2 cm above the height under its centre). Measured,
/// with the height under the centre (FootGap's gaps above the terrain are at most those), on the
/// simulator's crawl (`trajlib-dog
/// walk --record`): on flat ground every gap within 1.1 mm (RMS 0.2 mm); on two seeded
/// modular-rocks courses (13 walks, most with slips) within 27 mm, 99.9% within 22 mm, RMS at
/// most 3.7 mm. The same walks checked against the other course, or against their own moved
/// 5 cm along x, gave an RMS of 10-18 mm (where they had walked beyond the shared flat start)
/// while single gaps mostly stayed within 4 cm: the RMS is what tells a wrong terrain.
Status CheckOnTerrain(const Recording& recording, const Heightmap& terrain,
                      double tolerance = kOnTerrainTolerance,
                      double rms_tolerance = kOnTerrainRmsTolerance);

}  // namespace trajlib::dog
