// Recordings and demonstrated steps as records (see behaviour_record.h).
#include "drivers/dog/behaviour_record.h"

#include <utility>

#include "drivers/dog/recording_check.h"
#include "drivers/dog/step_record.h"

namespace trajlib::dog {
namespace {

void RowsToRecord(const std::vector<RecordingRow>& rows, records::RecordingRows* out) {
  out->mutable_t()->Reserve(static_cast<int>(rows.size()));
  out->mutable_trunk_poses()->Reserve(static_cast<int>(7 * rows.size()));
  out->mutable_joint_angles()->Reserve(static_cast<int>(kNumJoints * rows.size()));
  out->mutable_contacts()->Reserve(static_cast<int>(kNumLegs * rows.size()));
  for (const RecordingRow& row : rows) {
    out->add_t(row.t);
    for (int k = 0; k < 3; ++k) out->add_trunk_poses(row.trunk_position[k]);
    out->add_trunk_poses(row.trunk_orientation.w());
    out->add_trunk_poses(row.trunk_orientation.x());
    out->add_trunk_poses(row.trunk_orientation.y());
    out->add_trunk_poses(row.trunk_orientation.z());
    for (int j = 0; j < kNumJoints; ++j) out->add_joint_angles(row.q[j]);
    for (bool c : row.contact) out->add_contacts(c);
  }
}

// The rows of a record, unchecked beyond the column lengths.
StatusOr<std::vector<RecordingRow>> RowsFromRecord(const records::RecordingRows& in) {
  const int n = in.t_size();
  if (in.trunk_poses_size() != 7 * n || in.joint_angles_size() != kNumJoints * n ||
      in.contacts_size() != kNumLegs * n) {
    return Status::InvalidArgument(
        "the row columns disagree: " + std::to_string(n) + " times, " +
        std::to_string(in.trunk_poses_size()) + " pose numbers (want 7 per row), " +
        std::to_string(in.joint_angles_size()) + " joint angles (want 12 per row), " +
        std::to_string(in.contacts_size()) + " contact flags (want 4 per row)");
  }
  std::vector<RecordingRow> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    RecordingRow& row = rows[static_cast<std::size_t>(i)];
    row.t = in.t(i);
    const double* p = in.trunk_poses().data() + 7 * i;
    row.trunk_position = Eigen::Vector3d(p[0], p[1], p[2]);
    row.trunk_orientation = Eigen::Quaterniond(p[3], p[4], p[5], p[6]);  // w, x, y, z
    for (int j = 0; j < kNumJoints; ++j) row.q[j] = in.joint_angles(kNumJoints * i + j);
    for (int leg = 0; leg < kNumLegs; ++leg) row.contact[leg] = in.contacts(kNumLegs * i + leg);
  }
  return rows;
}

StatusOr<Stance> FeetFromRecord(const google::protobuf::RepeatedField<double>& in,
                                const char* field) {
  if (in.size() != 12) {
    return Status::InvalidArgument(std::string(field) + " holds " + std::to_string(in.size()) +
                                   " numbers, want 12");
  }
  Stance s;
  for (int k = 0; k < 12; ++k) s.feet[k] = in.Get(k);
  if (!s.IsFinite()) return Status::InvalidArgument(std::string(field) + " is not finite");
  return s;
}

StatusOr<std::array<bool, kNumLegs>> FlagsFromRecord(
    const google::protobuf::RepeatedField<bool>& in, const char* field) {
  if (in.size() != kNumLegs) {
    return Status::InvalidArgument(std::string(field) + " holds " + std::to_string(in.size()) +
                                   " flags, want 4");
  }
  std::array<bool, kNumLegs> f{};
  for (int leg = 0; leg < kNumLegs; ++leg) f[leg] = in.Get(leg);
  return f;
}

}  // namespace

records::Recording RecordingToRecord(const Recording& recording, std::string name) {
  records::Recording r;
  r.set_name(std::move(name));
  r.set_terrain(recording.terrain);
  r.set_note(recording.note);
  RowsToRecord(recording.rows, r.mutable_rows());
  return r;
}

StatusOr<Recording> RecordingFromRecord(const records::Recording& record) {
  const std::string who = "recording '" + record.name() + "'";
  StatusOr<std::vector<RecordingRow>> rows = RowsFromRecord(record.rows());
  if (!rows.ok()) return rows.status().WithContext(who);
  Recording recording;
  recording.terrain = record.terrain();
  recording.note = record.note();
  recording.rows = std::move(rows).value();
  TRAJLIB_RETURN_IF_ERROR(CheckRecording(recording).WithContext(who));
  return recording;
}

records::BehaviourStep BehaviourStepToRecord(const BehaviourStep& step) {
  records::BehaviourStep r;
  r.set_recording(step.recording);
  r.set_first_row(step.first_row);
  r.set_end_row(step.end_row);
  r.set_terrain(step.terrain);
  RowsToRecord(step.rows, r.mutable_rows());
  for (bool b : step.stance) r.add_stance(b);
  for (bool b : step.moving) r.add_moving(b);
  for (int k = 0; k < 12; ++k) r.add_start_feet(step.start.feet[k]);
  for (int k = 0; k < 12; ++k) r.add_end_feet(step.end.feet[k]);
  return r;
}

StatusOr<BehaviourStep> BehaviourStepFromRecord(const records::BehaviourStep& record) {
  const std::string who = "step of recording '" + record.recording() + "' rows " +
                          std::to_string(record.first_row()) + ".." +
                          std::to_string(record.end_row());
  BehaviourStep step;
  step.recording = record.recording();
  step.terrain = record.terrain();
  step.first_row = record.first_row();
  step.end_row = record.end_row();
  StatusOr<std::vector<RecordingRow>> rows = RowsFromRecord(record.rows());
  if (!rows.ok()) return rows.status().WithContext(who);
  step.rows = std::move(rows).value();
  if (step.rows.empty()) return Status::InvalidArgument(who + ": no rows");
  if (record.end_row() < record.first_row() ||
      record.end_row() - record.first_row() != step.rows.size()) {
    return Status::InvalidArgument(who + ": holds " + std::to_string(step.rows.size()) +
                                   " rows, not end_row - first_row");
  }
  const auto in_context = [&](Status s) { return s.WithContext(who); };
  StatusOr<std::array<bool, kNumLegs>> stance = FlagsFromRecord(record.stance(), "stance");
  if (!stance.ok()) return in_context(stance.status());
  StatusOr<std::array<bool, kNumLegs>> moving = FlagsFromRecord(record.moving(), "moving");
  if (!moving.ok()) return in_context(moving.status());
  StatusOr<Stance> start = FeetFromRecord(record.start_feet(), "start_feet");
  if (!start.ok()) return in_context(start.status());
  StatusOr<Stance> end = FeetFromRecord(record.end_feet(), "end_feet");
  if (!end.ok()) return in_context(end.status());
  step.stance = *stance;
  step.moving = *moving;
  step.start = *start;
  step.end = *end;
  for (std::size_t i = 0; i < step.rows.size(); ++i) {
    const Status s = CheckRecordingRow(step.rows[i], i == 0 ? nullptr : &step.rows[i - 1]);
    if (!s.ok()) {
      return in_context(s.WithContext("row " + std::to_string(step.first_row + i)));
    }
  }
  return step;
}

std::array<double, 4> BehaviourAction(const BehaviourStep& step, std::size_t index) {
  int moving = 0;
  for (int leg = 0; leg < kNumLegs; ++leg) {
    if (step.moving[leg]) moving |= 1 << leg;
  }
  return {kBehaviourActionLeg, static_cast<double>(index), static_cast<double>(step.rows.size()),
          static_cast<double>(moving)};
}

records::Trajectory BehaviourTrajectory(const std::vector<BehaviourStep>& steps, std::string note,
                                        std::string label) {
  records::Trajectory t;
  t.set_origin(records::ORIGIN_DEMONSTRATION);
  t.set_state_dim(kStepStateDim);
  t.set_action_dim(kStepActionDim);
  t.set_note(std::move(note));
  t.set_label(std::move(label));
  for (std::size_t i = 0; i < steps.size(); ++i) {
    for (int k = 0; k < kStepStateDim; ++k) t.add_states(steps[i].start.feet[k]);
    for (double a : BehaviourAction(steps[i], i)) t.add_actions(a);
    *t.add_behaviours() = BehaviourStepToRecord(steps[i]);
  }
  return t;
}

StatusOr<std::vector<BehaviourStep>> TrajectoryBehaviours(const records::Trajectory& trajectory) {
  if (trajectory.state_dim() != kStepStateDim || trajectory.action_dim() != kStepActionDim) {
    return Status::InvalidArgument(
        "a behaviour trajectory has states of 12 and actions of 4 numbers");
  }
  const int segments = trajectory.states_size() / kStepStateDim;
  if (trajectory.behaviours_size() != segments ||
      trajectory.actions_size() != segments * kStepActionDim) {
    return Status::InvalidArgument("it holds " + std::to_string(segments) + " segments and " +
                                   std::to_string(trajectory.behaviours_size()) +
                                   " behaviours; want one per segment");
  }
  std::vector<BehaviourStep> steps;
  steps.reserve(static_cast<std::size_t>(segments));
  for (int i = 0; i < segments; ++i) {
    const std::string where = "segment " + std::to_string(i);
    StatusOr<BehaviourStep> step = BehaviourStepFromRecord(trajectory.behaviours(i));
    if (!step.ok()) return step.status().WithContext(where);
    for (int k = 0; k < kStepStateDim; ++k) {
      if (trajectory.states(kStepStateDim * i + k) != step->start.feet[k]) {
        return Status::InvalidArgument(where + ": its state is not its step's start_feet");
      }
    }
    const std::array<double, 4> action = BehaviourAction(*step, static_cast<std::size_t>(i));
    for (int k = 0; k < kStepActionDim; ++k) {
      if (trajectory.actions(kStepActionDim * i + k) != action[static_cast<std::size_t>(k)]) {
        return Status::InvalidArgument(where + ": its action is not (" +
                                       std::to_string(static_cast<int>(kBehaviourActionLeg)) +
                                       ", index, rows, moving legs)");
      }
    }
    steps.push_back(std::move(step).value());
  }
  return steps;
}

}  // namespace trajlib::dog
