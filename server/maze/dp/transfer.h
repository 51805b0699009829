// Carrying a policy from solved mazes to a new one through local features (thesis 2.3.2):
// solved maze → (local features, local action) pairs → classifier → the new maze's policy.
#pragma once

#include <cstdint>
#include <vector>

#include "server/maze/dp/local_features.h"
#include "server/maze/dp/maze_mdp.h"
#include "server/maze/dp/policy_classifier.h"
#include "server/maze/dp/value_iteration.h"

namespace trajlib::maze::dp {

/// The training pairs of one solved maze.
struct LocalPairs {
  int dim = 0;
  std::vector<float> features;  ///< dim per pair
  std::vector<LocalAction> actions;
  size_t size() const { return actions.size(); }
};

/// Describes every state of a solved maze by its local features and its policy action in the
/// same local frame. With `goal_valued_only`, states whose value did not come from the goal
/// (from_goal < 1/2: their greedy action is uninformed) and states inside holes are left out.
/// kInvalidArgument when the sizes of `policy` or `value` do not match the MDP.
StatusOr<LocalPairs> DescribeSolvedMaze(const MazeMdp& mdp, const LocalFeatures& features,
                                        const std::vector<uint8_t>& policy,
                                        const ValueFunction& value, bool goal_valued_only = true);

/// Adds `pairs` to `classifier` (dims must match: kInvalidArgument otherwise;
/// PolicyClassifier::Add's errors). The tree must be rebuilt afterwards.
Status AddPairs(const LocalPairs& pairs, PolicyClassifier* classifier);

/// The local features and frames of every state of a maze, computed once per maze.
struct MazeDescription {
  int dim = 0;
  std::vector<float> features;  ///< dim per state
  std::vector<float> frames;    ///< forward (x, y) per state
};
MazeDescription DescribeMaze(const MazeMdp& mdp, const LocalFeatures& features);

/// The initial global policy of a new maze (2.3.2): per state, the classifier's local action
/// turned back into the state's frame and snapped to the nearest of the MDP's actions.
/// kFailedPrecondition when the classifier is not built; kInvalidArgument when the description
/// does not match the MDP or the classifier.
StatusOr<std::vector<uint8_t>> InitialPolicy(const MazeMdp& mdp, const MazeDescription& description,
                                             const PolicyClassifier& classifier);

}  // namespace trajlib::maze::dp
