// Demonstration recordings and demonstrated steps as records (records.proto Recording,
// BehaviourStep): the form exported libraries carry and the store keeps.
#pragma once

#include <string>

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

}  // namespace trajlib::dog
