// Transfer of whole libraries (thesis 4.4, Algorithm 1; 4.5, Algorithm 2): every step of the
// source libraries, demonstrated behaviour or planner step, is matched on the target terrain
// (feature_match.h: one match; algorithm2_match.h: every match, modified where needed) and
// moved there with all its states; the result is the transferred library's trajectories.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "idl/status.h"
#include "records.pb.h"
#include "server/dog/transfer/algorithm2_match.h"
#include "server/dog/transfer/behaviour_modification.h"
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
  /// Algorithm 1's sampling and threshold.
  MatchParams match;
  /// Threads that build the target's tables and match the steps (0: the machine's cores).
  int threads = 0;
  /// Called on the calling thread after the target's tables are built, with (0, total), and
  /// after each batch of matched steps with (done, total); returning false cancels the transfer
  /// (TransferResult::cancelled, no trajectories). May be empty.
  std::function<bool(std::size_t done, std::size_t total)> progress;
  /// 1: Algorithm 1 (`match`: one match per step, the states moved rigidly); 2: Algorithm 2
  /// (`algorithm2`: every match of a step, each a trajectory of its own; with
  /// `algorithm2.modify`, a demonstrated step is modified by `modification` where the foot check
  /// asks for it). Anything else is kInvalidArgument.
  int algorithm = 1;
  /// Algorithm 2's parameters (its `sampling` is the target's sampling, as `match` is
  /// Algorithm 1's).
  Algorithm2Params algorithm2;
  /// How far Algorithm 2 may modify a demonstrated step (with algorithm2.modify).
  ModificationParams modification;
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
  /// Per source step in order: its best error (m²; infinity when unplaceable; Algorithm 2: its
  /// first match's proposal error, infinity without a match).
  std::vector<double> best_errors;
  /// Algorithm 2 (zero for Algorithm 1): matches stored modified, matches the variance fallback
  /// chose, and searches whose modification inverse kinematics refused.
  std::size_t modified = 0;
  std::size_t fallbacks = 0;
  std::size_t refusals = 0;
  /// Algorithm 2: matches stored that chained placement added (Algorithm2Params::chain).
  std::size_t chained = 0;
  bool cancelled = false;
};

/// Matches and moves every step of `sources` onto `target` (named `target_name`). A behaviour's
/// rows keep their joint angles (they are the step's own motion) and their times; trunk poses and
/// feet move with the match's rigid motion. Algorithm 2 writes one trajectory per accepted match
/// (Algorithm2Matcher::Match, the step's matches in their order; then, with
/// Algorithm2Params::chain, the matches chained placement added: from each demonstrated step's
/// first match, and from each match chained from one, breadth first in source order, the steps
/// before and after it in its recording moved by the same motion, checked with
/// Algorithm2Matcher::Chain, where no match of theirs lies within chain_follow and
/// chain_follow_yaw already; chaining and writing the trajectories come after the last progress
/// call); a modified match's rows have
/// the joint angles of ModifyRows with its deltas (the feet at the shifted heights, trunk poses
/// and times kept) before the move, its start and end feet by forward kinematics of its first
/// and last rows; its TransferOrigin says what Algorithm 2 decided (records.proto). A step
/// Algorithm 2 cannot prepare (no frame, or its frame off its terrain) counts unplaceable, one
/// without a match discarded. kInvalidArgument for an algorithm other than 1 or 2, naming the
/// library and trajectory
/// for a trajectory that is neither steps nor behaviours (TrajectorySteps,
/// TrajectoryBehaviours), a source without terrain or trajectories; the matcher's parameter
/// errors. Deterministic: the result does not depend on `threads`.
StatusOr<TransferResult> TransferLibraries(const std::vector<TransferSource>& sources,
                                           const Heightmap& target, const std::string& target_name,
                                           const PcaBasis& basis, const TransferOptions& options);

}  // namespace trajlib::dog::transfer
