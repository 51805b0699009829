// Pictures of the value-function transfer experiment (thesis figs 2.4-2.7): relative computation
// against the number of training mazes, from the JSON documents `exp-dp-transfer --json` prints.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "idl/status.h"

namespace trajlib::cli {

/// One curve: relative computation (transfer backups ÷ value-iteration backups) per number of
/// training mazes.
struct TransferCurve {
  std::string label;
  std::map<int, double> relative;
};

/// The curves of one `exp-dp-transfer --json` document `text` (read from `file`, for errors):
/// with `per_sequence`, one per training sequence and then their mean; otherwise the mean only.
/// `label` names the mean curve; empty: made from the run's settings (description, actions,
/// fraction of full updates). kInvalidArgument, naming the file and the field, for a document
/// that is not such a result (not JSON, no relative_computation, a count that is not a number,
/// a value that is not a finite number ≥ 0, and, when the label is made from them, a setting of
/// the wrong kind: a description that is not a string, actions that are not a positive integer,
/// a fraction outside [0, 1]).
StatusOr<std::vector<TransferCurve>> TransferCurvesFromJson(const std::string& text,
                                                            const std::string& file,
                                                            bool per_sequence,
                                                            const std::string& label = "");

/// Draws `curves` to `path` (PNG or SVG by extension): relative computation on y (0 to at
/// least 1, value iteration's 1.0 dashed, the 0.3 target dotted), training mazes on x, and
/// below the plot a legend naming each curve and both reference lines. kInvalidArgument for no
/// curves or no points; kIo when the file cannot be written.
Status RenderTransferCurves(const std::vector<TransferCurve>& curves, const std::string& title,
                            const std::string& path);

}  // namespace trajlib::cli
