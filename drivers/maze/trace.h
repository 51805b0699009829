// Trial traces of the marble maze: the state, the action the policy chose and the library
// segment it came from at every control period (thesis fig 3.7), and their JSON file format.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "idl/status.h"

namespace trajlib::maze {

/// One control period of a trial.
struct TraceStep {
  std::array<double, 4> state{};   ///< (x, y, dx, dy) as the driver reported it
  std::array<double, 2> action{};  ///< (fx, fy) applied, N
  uint64_t segment = 0;            ///< the library segment that answered (trajectory << 32 | step)
  double distance = 0;             ///< its effective distance from the state
};

/// One trial (one start) of a run.
struct TrialTrace {
  std::string maze;     ///< the layout's name
  std::string library;  ///< the library that was queried
  int index = 0;        ///< the start's number in the run
  std::string end;      ///< "goal", "hole" or "timeout"
  std::vector<TraceStep> steps;
  /// With end "hole": the hole's index in the layout; -1 when not known (traces written before
  /// it was recorded).
  int hole = -1;
  /// The control period (s), so that steps give the trial's time; 0 when not known.
  double period_s = 0;
  /// The steps (indices into `steps`) at which the client saw a stall and asked for growth from
  /// that state, in order.
  std::vector<int> stalls;
};

/// The traces of a run as one JSON document:
/// {"traces": [{"maze", "library", "index", "end", "steps": [{"s": [x,y,dx,dy], "a": [fx,fy],
/// "segment": id, "d": distance}, ...], "hole": i (only when >= 0), "period": s (only when
/// > 0), "stalls": [step, ...]}, ...]}.
std::string TracesToJson(const std::vector<TrialTrace>& traces);

/// Parses TracesToJson's format (`source` names it in errors): kInvalidArgument naming the
/// field for a missing, mistyped or non-finite value. "hole", "period" and "stalls" may be
/// missing (older traces): -1, 0 and none then; a stall outside the steps is refused.
StatusOr<std::vector<TrialTrace>> ParseTraces(std::string_view json_text, std::string_view source);

/// Reads and parses a trace file; kNotFound / kIo when it cannot be read.
StatusOr<std::vector<TrialTrace>> ReadTraceFile(const std::string& path);

}  // namespace trajlib::maze
