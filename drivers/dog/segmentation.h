// Cutting a demonstration recording (recording.h) into steps that each begin with four feet
// down (thesis 4.3): what the server does with an uploaded demonstration.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/dog/model.h"
#include "drivers/dog/recording.h"
#include "drivers/dog/stance.h"
#include "idl/status.h"

namespace trajlib::dog {

// Contact chatter. The contact flags of a recording are raw: a foot counts as in contact from a
// 0.1 N normal force on (sim/dog_world.h). Measured on the simulator's crawl (`trajlib-dog walk
// --distance 0.8 --record`; flat ground, seeds 1-3: 32 steps gave 248-271 raw false-to-true
// changes; 13 walks with seeds 1-10, most with --slip, on the 2-board modular-rocks courses of
// `trajlib terrain generate --seed 1` and `--seed 5`, `--runout 0.3`): a landing foot bounces
// for about 0.3 s (contacts of 1-4 periods between gaps of 1-9), a foot put down lightly reads
// single-period contacts for longer; a stance foot that the body shift unloads reads "no
// contact" for up to 13 periods on flat ground and up to 32 on rocks with slips; a flight lasts
// 36-60 periods and may brush a rock for a few.
// So a foot's contact is debounced with two holds. It lifts off where it has no contact for
// kLiftOffHoldPeriods periods in a row (20 = 0.2 s: longer than the stance gaps on flat ground,
// shorter than any flight), dated to the first of them. It touches down at its first contact
// after that, provided it does not lift off again within kTouchdownHoldPeriods periods (10 =
// 0.1 s: a brush in mid-flight with 0.2 s of flight after it is no touchdown, and the boundary is
// the first contact, not the end of the bounce); the recording ending first counts as holding. With
// (10, 20) the flat walks give 32, 32 and 31 touchdowns (the third recording ends in its last
// flight): one per step. On rocks with slips a stance foot unloaded for longer than 0.2 s across a
// touchdown merges two steps into one with two moving legs (29 touchdowns for 32 steps on the worst
// walks; 31 for 32 without slips); holds of (10, 15), (10, 25), (10, 30) and (5, 30) did no better
// on the same walks.
inline constexpr int kTouchdownHoldPeriods = 10;
inline constexpr int kLiftOffHoldPeriods = 20;

/// One step of a demonstration: a stretch of its recording's rows, and what the library needs
/// to index and play it (thesis 4.3).
struct BehaviourStep {
  std::string recording;      ///< name of the source recording
  std::string terrain;        ///< the terrain it was recorded on (the recording's), may be empty
  std::size_t first_row = 0;  ///< the step is rows [first_row, end_row) of its recording
  std::size_t end_row = 0;
  std::vector<RecordingRow> rows;  ///< those rows as recorded (raw contact flags)
  /// Stance configuration: the legs down at the first row, and the legs that are in the air at
  /// some row of the step (both debounced, in leg order).
  std::array<bool, kNumLegs> stance{};
  std::array<bool, kNumLegs> moving{};
  Stance start;  ///< foot centres at the first row (FootCentres, forward kinematics)
  Stance end;    ///< foot centres at the last row
};

/// How to segment.
struct SegmentOptions {
  /// Keep the whole recording as one behaviour (no cutting, nothing dropped).
  bool whole = false;
  int touchdown_hold = kTouchdownHoldPeriods;  ///< periods, >= 1
  int lift_off_hold = kLiftOffHoldPeriods;     ///< periods, >= 1
};

/// What Segment made of a recording.
struct Segmentation {
  std::vector<BehaviourStep> steps;
  int touchdowns = 0;            ///< == steps.size() unless whole (then 1 step)
  std::size_t lead_in_rows = 0;  ///< rows dropped before the first step (0 when whole)
  std::size_t tail_rows = 0;     ///< rows dropped after the last step (0 when whole)
};

/// The debounced contact of every row, per leg (see kTouchdownHoldPeriods above): a foot in
/// contact lifts off at row i when its raw flag is false for rows [i, i + lift_off_hold); a
/// foot in the air touches down at row i when its raw flag is true there and it does not lift
/// off at any row in (i, i + touchdown_hold] (rows past the end do not lift off). A foot starts
/// in contact unless it lifts off at row 0. Holds below 1 count as 1.
std::vector<std::array<bool, kNumLegs>> DebouncedContacts(const std::vector<RecordingRow>& rows,
                                                          int touchdown_hold, int lift_off_hold);

/// Cuts `recording` (named `name`, e.g. its file name) into steps (thesis 4.3).
///
/// A touchdown is a row where a foot's debounced contact turns true and all four feet are then
/// down (several feet landing in the same period, or a foot landing while another is still in
/// the air and the last of them landing later, make one touchdown, and a step with several
/// moving legs). The steps begin where the dog first stands on four feet and at each touchdown
/// after that, and each ends at the next touchdown, that row included: a step starts and ends
/// with four feet down, holds exactly one touchdown (its last row), and shares its last row with
/// the next step's first. So the number of steps equals the number of touchdowns.
/// What is dropped: the lead-in, i.e. the rows before the dog first stands on four feet (none
/// when the recording begins standing; a landing that ends the lead-in is not a touchdown, since
/// the step before it was not recorded from its start); and the tail after the last touchdown
/// (standing, or a step that the recording cuts off before its foot lands).
/// With options.whole, the recording is one behaviour: all its rows, its stance the debounced
/// contacts at row 0, start and end at the first and last rows.
/// Errors (kInvalidArgument): no rows; no touchdown at all ("no foot lifts and lands again"),
/// also when whole. The rows are taken as they are: check them first (CheckRecording,
/// ReadRecordingCsv). Pure and thread-safe.
StatusOr<Segmentation> Segment(const Recording& recording, std::string_view name,
                               const SegmentOptions& options = {});

}  // namespace trajlib::dog
