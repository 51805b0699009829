// exp-transfer's modified-terrain mode (thesis fig 4.10): a source course whose last part is
// replaced by new rocks, its own demonstrations transferred onto it, and the matches counted on
// the unchanged and on the replaced part.
#pragma once

#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/segmentation.h"
#include "idl/status.h"
#include "server/dog/transfer/library_transfer.h"
#include "server/dog/transfer/pca_basis.h"

namespace trajlib::experiments {

/// One source course and the demonstrations recorded on it. The pointers must outlive the call.
struct ModifiedCourseSource {
  std::string name;
  const dog::Heightmap* terrain = nullptr;
  /// One per demonstration, each on `terrain`; library = the demonstration's name.
  std::vector<dog::transfer::TransferSource> libraries;
  /// The same demonstrations' steps as recorded, in the same order.
  std::vector<const std::vector<dog::BehaviourStep>*> steps;
};

struct ModifiedOptions {
  double replace_after = 0.6;  ///< m: the part from here on (run-out included) gets new rocks
  uint64_t replace_seed = 9;   ///< seed of the new rocks (modular rocks)
  double seam = 0;             ///< m of blend at the seam (dog::ReplaceRegion; 0: sharp)
  double position_m = 0.02;    ///< "matched back": within this of where it was recorded
  double yaw_deg = 5;          ///< and within this heading
  /// A node counts as changed when the modification moved it by more than this (m).
  double changed_height = 0.002;
  dog::transfer::MatchParams match;
  bool verbose = false;  ///< one line per match on the replaced part on `log`
};

/// True when a foot centre at x (m) touches the replaced part x >= x_from: its ball (radius
/// dog::kFootRadius) reaches the seam.
bool FootTouchesReplaced(double x, double x_from);

/// True when any of `step`'s footholds (its start and end feet) touches the replaced part.
bool StepTouchesReplaced(const dog::BehaviourStep& step, double x_from);

/// The largest height change (m) between `before` and `after` of a node within dog::kFootRadius
/// (horizontally) of one of `step`'s footholds (its start and end feet). The maps share a grid.
double ChangeUnderFootholds(const dog::BehaviourStep& step, const dog::Heightmap& before,
                            const dog::Heightmap& after);

/// True when any of `step`'s footholds lies within dog::kFootRadius (horizontally) of a node of
/// `before` whose height differs from `after`'s by more than `tolerance` (m). The maps share a
/// grid.
bool StepTouchesChangedCells(const dog::BehaviourStep& step, const dog::Heightmap& before,
                             const dog::Heightmap& after, double tolerance);

/// True when the feature window (local_feature.h: 0.336 m × 0.18 m) of a frame at (x, y, yaw)
/// lies wholly before x_from: the match there saw none of the new ground.
bool WindowBefore(double x, double y, double yaw, double x_from);

/// Replaces `source`'s course from options.replace_after on by new modular rocks
/// (dog::ReplaceWithNewTerrain), transfers its demonstrations onto the result
/// (TransferLibraries) and returns {"name", "replace_after_m", "replace_seed", "steps",
/// "matched", "discarded", "unchanged": {"steps", "matched_back", "fraction"} (steps whose
/// recorded footholds all lie before the seam, matched back within the tolerances),
/// "window_before": the same for steps whose recorded feature window lies wholly before the seam,
/// "replaced_steps" (steps recorded with a foothold on the replaced part), "matches_on_replaced"
/// (matches whose moved footholds touch the replaced part: fig 4.10's count),
/// "matches_on_changed_cells", "errors": {"matched_back", "replaced_own", "on_replaced"}: each
/// {"n", "min", "median", "max"} of best squared PCA errors (m²) — of the unchanged steps that
/// matched back, of the replaced steps' best poses (discarded or not), of the matches on the
/// replaced part — "seconds"}. Errors: ReplaceWithNewTerrain's and TransferLibraries's.
StatusOr<nlohmann::json> TransferOntoModified(const ModifiedCourseSource& source,
                                              const dog::transfer::PcaBasis& basis,
                                              const ModifiedOptions& options, std::FILE* log);

}  // namespace trajlib::experiments
