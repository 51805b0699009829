// Transfer of whole libraries (thesis 4.4, Algorithm 1): every step of the source libraries,
// demonstrated behaviour or planner step, is matched on the target terrain (feature_match.h)
// and, when it matches, moved there with all its states; the result is the transferred
// library's trajectories.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "records.pb.h"
#include "server/dog/transfer/feature_match.h"
#include "server/dog/transfer/pca_basis.h"

namespace trajlib::dog::transfer {

/// One library to transfer from: a dog library of kind "behaviour" or "step" (its trajectories
/// as the store holds them) on `terrain`. The pointers must outlive the call.
struct TransferSource {
  std::string library;
  std::string terrain_name;
  const Heightmap* terrain = nullptr;
  const std::vector<records::Trajectory>* trajectories = nullptr;
};

struct TransferOptions {
  MatchParams match;
  /// Threads that build the target's tables and match the steps (0: the machine's cores).
  int threads = 0;
  /// Called on the calling thread after the target's tables are built, with (0, total), and
  /// after each batch of matched steps with (done, total); returning false cancels the transfer
  /// (TransferResult::cancelled, no trajectories). May be empty.
  std::function<bool(std::size_t done, std::size_t total)> progress;
};

struct TransferResult {
  /// One trajectory per matched step (no id: the store assigns it), in source order: its one
  /// segment the moved step (state the moved start feet; a behaviour's action
  /// BehaviourAction(step, 0) and its moved rows, a planner step's action with the moved target),
  /// and transfers[0] its TransferOrigin.
  std::vector<records::Trajectory> trajectories;
  std::size_t source_steps = 0;
  std::size_t discarded = 0;    ///< best error above the threshold
  std::size_t unplaceable = 0;  ///< no frame, or its frame's origin off its own terrain
  /// Per source step in order: its best error (m²; infinity when unplaceable).
  std::vector<double> best_errors;
  bool cancelled = false;
};

/// Matches and moves every step of `sources` onto `target` (named `target_name`). A behaviour's
/// rows keep their joint angles (they are the step's own motion) and their times; trunk poses and
/// feet move with the match's rigid motion. kInvalidArgument naming the library and trajectory
/// for a trajectory that is neither steps nor behaviours (TrajectorySteps,
/// TrajectoryBehaviours), a source without terrain or trajectories; the matcher's parameter
/// errors. Deterministic: the result does not depend on `threads`.
StatusOr<TransferResult> TransferLibraries(const std::vector<TransferSource>& sources,
                                           const Heightmap& target, const std::string& target_name,
                                           const PcaBasis& basis, const TransferOptions& options);

}  // namespace trajlib::dog::transfer
