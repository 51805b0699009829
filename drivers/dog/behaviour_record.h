// Demonstration recordings and demonstrated steps as records (records.proto Recording,
// BehaviourStep): the form exported libraries carry and the store keeps.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/recording.h"
#include "drivers/dog/segmentation.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::dog {

// Every function here is pure and thread-safe.

/// The record of `recording` named `name`. Every number is copied exactly.
records::Recording RecordingToRecord(const Recording& recording, std::string name);

/// The recording of a record (its name stays in the record). kInvalidArgument when the row
/// columns disagree in length (t: n, trunk_poses: 7n, joint_angles: 12n, contacts: 4n), and
/// every refusal of CheckRecording ("row i (t ...): FIELD: ...").
StatusOr<Recording> RecordingFromRecord(const records::Recording& record);

/// The record of `step`. Every number is copied exactly.
records::BehaviourStep BehaviourStepToRecord(const BehaviourStep& step);

/// The step of a record. kInvalidArgument, naming the step's recording and rows: row columns
/// of unequal length, no rows, end_row − first_row not the number of rows, stance or moving
/// not 4 flags, start_feet or end_feet not 12 finite numbers, and every refusal of
/// CheckRecording for its rows (counted from the step's first row).
StatusOr<BehaviourStep> BehaviourStepFromRecord(const records::BehaviourStep& record);

// Demonstrated steps in a library (thesis 4.3). A library of kind kBehaviourKind (robot dog,
// its environment_id the terrain) holds one trajectory per uploaded demonstration whose segments
// are its steps: segment i's state is step i's start feet (12 numbers, as in a step library, so
// the same policy query finds the nearest step by the four foot distances), its action
// BehaviourAction, and the trajectory's behaviours[i] the whole step (records.proto).

/// The kind of a library of demonstrated steps (records.proto Library.kind).
inline constexpr std::string_view kBehaviourKind = "behaviour";

/// The leg number of a demonstrated step's action. It names no leg: StepFromAction
/// (step_record.h) refuses the action, so a client that plays only planner steps refuses a
/// behaviour rather than misplays it.
inline constexpr double kBehaviourActionLeg = -1;

/// The action of step `index` of a trajectory (kStepActionDim numbers, so that behaviours and
/// planner steps can share one library): (kBehaviourActionLeg, index, the step's number of rows,
/// its moving legs as a bit mask, bit i for leg i in Leg order).
std::array<double, 4> BehaviourAction(const BehaviourStep& step, std::size_t index);

/// The steps of one demonstration as one library trajectory: segment i holds steps[i].start,
/// BehaviourAction(steps[i], i) and BehaviourStepToRecord(steps[i]) as behaviours[i]. Origin
/// demonstration, dimensions 12 and 4, `note` and `label` as given, no id (the store assigns
/// it). Every number copied exactly.
records::Trajectory BehaviourTrajectory(const std::vector<BehaviourStep>& steps, std::string note,
                                        std::string label);

/// The demonstrated steps of a library trajectory, in segment order. kInvalidArgument naming the
/// segment ("segment 3: ...") unless the dimensions are 12 and 4, there is one behaviour per
/// segment, each passes BehaviourStepFromRecord, and each segment's state and action are what
/// BehaviourTrajectory writes for its step (exactly).
StatusOr<std::vector<BehaviourStep>> TrajectoryBehaviours(const records::Trajectory& trajectory);

}  // namespace trajlib::dog
