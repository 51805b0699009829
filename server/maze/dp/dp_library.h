// A solved DP policy as a library of kind "value-policy", served through the same nearest-
// neighbour policy query as the trajectory libraries of ch. 3.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/maze/simulator.h"
#include "idl/status.h"
#include "records.pb.h"
#include "server/maze/dp/maze_mdp.h"

namespace trajlib::maze::dp {

/// The library kind of a served DP policy (records::Library.kind).
inline constexpr char kValuePolicyKind[] = "value-policy";

struct DpLibraryOptions {
  /// The library's name (storage::ValidateLibraryName rules; `trajlib import --name` replaces
  /// it).
  std::string name = "dp";
  /// Free text for the library record; empty: one saying how the policy was made.
  std::string description;
  /// Segments per trajectory at most. Nodes are stored in grid order, one trajectory per grid
  /// row of y (6,144 nodes on the thesis's grid) cut at this size, so that every record stays
  /// small and feedback rewrites little.
  size_t max_segments = 100000;
  /// Leave out nodes whose position is on the board but cut off from the goal through free space
  /// (maze::CSpaceGrid at 2 mm): no trial reaches them.
  bool skip_unreachable = true;
};

/// Whether the position of a grid node is somewhere the marble can be: farther than
/// Layout::ContactDistance from every wall and board edge, outside every hole and outside the
/// goal zone (a node there is terminal: the trial has ended before any query).
bool IsFreeNode(const Layout& layout, const MazeState& node);

/// The library of the grid policy `actions` (one action index per node of mdp.grid(), e.g.
/// ValueIteration::policy()): robot ROBOT_MAZE, kind kValuePolicyKind, state_dim 4, action_dim 2,
/// the maze's default metric (core::DefaultMetric: weights 100, 100, 10, 10), environment_id the
/// layout's name and environment its JSON (maze::LayoutToJson), and one segment per kept node
/// (IsFreeNode, reachability by `options`), in node index order: its state the node's (x, y,
/// dx, dy), its action the node's force (fx, fy) in N. Trajectory ids are 1, 2, ... (origin
/// ORIGIN_PLANNER). Answering a query with the nearest stored node under the metric serves the
/// grid policy (GridPolicy) at grid resolution.
/// kInvalidArgument when `actions` does not hold one entry per node, the entry of a kept node is
/// not an action of `mdp`, options.max_segments is 0, or no node is kept.
StatusOr<records::LibraryFile> MakeDpLibrary(const MazeMdp& mdp,
                                             const std::vector<uint8_t>& actions,
                                             const DpLibraryOptions& options = {});

/// The same for the greedy policy of `values` (one per node): each node's action is
/// GreedyNodeAction(mdp, values, node). kInvalidArgument when `values` does not hold one value
/// per node, or as above.
StatusOr<records::LibraryFile> MakeDpLibraryFromValues(const MazeMdp& mdp,
                                                       const std::vector<float>& values,
                                                       const DpLibraryOptions& options = {});

}  // namespace trajlib::maze::dp
