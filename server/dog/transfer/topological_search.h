// The topological graph over transferred steps and its best-first search (thesis 4.4.1, fig 4.6):
// nodes are the start, the goal and every step; an edge walks from the end of one step to the
// start of another, the footstep planner filling the gap; a path is the steps to play and the
// planner's steps between them.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "drivers/dog/stance.h"

namespace trajlib::dog::transfer {

/// A node of the graph: a step that can be played from its start stance and leaves the robot in
/// its end stance.
struct GraphStep {
  Stance start;
  Stance end;
  bool demonstrated = true;  ///< a demonstrated behaviour (false: a transferred planner step)
  /// False: the search never enters it (e.g. its start or end is a stance the planner refuses on
  /// this terrain: a foot off it or in the ground), nor counts it among a node's neighbours.
  bool usable = true;
  /// False: no gap plan can land on its start (a foot stands where the planner puts none, or
  /// the planner refuses the stance); the search enters it only by a join (SearchParams: a
  /// stance already within the gap target of its start).
  bool plannable_start = true;
  /// False: no gap plan can leave its end (the planner refuses it as a start: a demonstrated
  /// gap crossing ends with a foot out of the reach of the body pose the planner assumes); the
  /// search leaves it only by a join, e.g. into its `next`.
  bool plannable_end = true;
  /// The step that followed this one in its source demonstration (an index into the graph's
  /// steps; -1: none, or it was not transferred): always a successor of this step's end, besides
  /// its nearest neighbours, and joined without a plan when its start lies within the gap
  /// target.
  int next = -1;
};

/// What the footstep planner made of one gap.
struct GapPlan {
  bool found = false;
  std::vector<Step> steps;  ///< from the gap's start; empty when the two stances already meet
  Stance end;               ///< the stance after them
};

/// Where a gap is planned to: the feet's centroid within `radius` of `centre`, and, for a gap
/// into a step, the feet within `stance_tolerance` (sum of the four foot distances, m) of the
/// step's start stance `stance`: a demonstrated behaviour is played only from near its recorded
/// start (the library-mode client's max_behaviour_distance). No stance for the goal.
struct GapTarget {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0;
  std::optional<Stance> stance;
  double stance_tolerance = 0;
};

/// Plans from `from` into `to` (the footstep planner's GoalRegion with its stance). Called by
/// the search, from several threads at once when SearchParams::threads > 1 (then it must be
/// thread-safe); should be deterministic for a given input.
using GapFiller = std::function<GapPlan(const Stance& from, const GapTarget& to)>;

struct SearchParams {
  /// Each node's end connects to the starts of this many nearest steps (sum of the four foot
  /// distances), and to the goal when its centroid is among as near.
  int neighbours = 5;
  /// Every node's end connects to the goal as well, however far (its optimistic cost, the
  /// planner steps of the centroid gap, keeps it behind nearer steps): where no step was
  /// transferred (new ground on the way to the goal) the planner crosses the rest. False: only
  /// as `neighbours` says.
  bool goal_from_every_node = true;
  /// Cost of a step of each kind: planner steps cost more, they are riskier (4.4.1).
  double demonstrated_cost = 1.0;
  double planned_cost = 3.0;
  /// The planner aims the centroid within this of the next step's start centroid (m), and the
  /// feet within stance_tolerance (sum of the four foot distances, m) of its start stance: below
  /// the 0.12 m within which the library-mode client plays a behaviour, above the 2 cm foothold
  /// lattice's worst case (4 · 1.4 cm). A step whose start already lies so near where the robot
  /// stands is *joined*: entered without a plan (what the planner would answer with no steps),
  /// also from an end or into a start the planner refuses (GraphStep::plannable_end,
  /// plannable_start). Steps matched one by one near their demonstrated places end and start
  /// some centimetres apart (each match snaps to the sampled poses on its own).
  double gap_radius = 0.03;
  double stance_tolerance = 0.10;
  /// An edge into a step that needs no planner step (a join, or a gap plan of no steps) costs
  /// this much more per stance_tolerance of foot distance (sum of the four) between the tail's
  /// end and the step's start: without it a join past a demonstrated step (its successor's
  /// start lies within the target too, one foot a crawl step away) was cheaper than playing
  /// it. A tolerance's mismatch costs as much as ten demonstrated steps: at 3 (a planner step)
  /// the search still joined past demonstrated steps whose foot moved less than 3.3 cm (2 of
  /// the 28 on the gap demonstration's own course). Gaps filled by planner steps are not
  /// charged (they land within the tolerance, and charging them as well took the rocks
  /// course's search to the 400-plan cap).
  double mismatch_cost = 10.0;
  /// The goal is reached when the feet's centroid lies within this of it (m).
  double goal_radius = 0.05;
  /// Largest centroid move (m) of one step of either kind, for the search's optimistic edge
  /// costs (the planner's max_step_length / 4).
  double max_centroid_move = 0.05;
  /// Longest horizontal move (m) of one foot in one planner step (the planner's
  /// max_step_length): a gap whose feet lie D (sum of the four horizontal foot distances) from
  /// the next step's start needs at least ceil((D - stance_tolerance) / max_step_length) planner
  /// steps, a bound in the optimistic edge costs.
  double max_step_length = 0.2;
  /// The heuristic's centroid move per step (m): the goal's centroid distance over it, times
  /// the cheaper step cost. 0: the median centroid move (start to end) of the usable
  /// demonstrated steps, within [min_heuristic_move, max_centroid_move] (max_centroid_move when
  /// there are none): what the path's steps will really move. That is not admissible (a planner
  /// step can move the centroid up to max_centroid_move), but with max_centroid_move, about
  /// twice a demonstrated crawl's move, A* plans every edge whose optimistic cost is below the
  /// path's (hundreds of gap plans on a 1 m course); the path found costs at most
  /// max_centroid_move / heuristic_move times the cheapest. Set max_centroid_move here for A*.
  double heuristic_move = 0;
  double min_heuristic_move = 0.01;
  /// The heuristic is multiplied by this as well: above 1 a weighted A* whose path costs at most
  /// this much more again and which plans fewer gaps.
  double heuristic_weight = 1.0;
  /// The search gives up after this many gap plans.
  int max_gap_plans = 400;
  /// When the search takes an edge whose gap is not planned yet, it plans it together with the
  /// next unplanned edges of its queue, this many gaps in all (speculatively: the results go
  /// into the cache, and the search then goes on exactly as it would have planning one gap at a
  /// time). The batch depends on this number, not on `threads`: the same search on any number
  /// of threads plans the same gaps and finds the same path.
  int batch_gaps = 8;
  /// Threads that plan one batch's gaps at once (1: on the calling thread alone; 0: the
  /// machine's cores). The filler must be thread-safe when this is not 1.
  int threads = 1;
};

/// One element of a path: planner steps filling a gap, then (unless it is the last element,
/// which reaches the goal) one graph step.
struct PathElement {
  std::vector<Step> filler;
  int step = -1;  ///< index into the graph's steps; -1 for the last element's goal
};

struct SearchResult {
  bool found = false;
  std::vector<PathElement> path;  ///< from the start to the goal, in order
  double cost = 0;
  int demonstrated = 0;  ///< graph steps on the path that are demonstrated
  int planned = 0;       ///< planner steps: the fillers' and the transferred planner steps
  int gap_plans = 0;     ///< planner calls made (cache misses), the speculative ones included
  int expansions = 0;
  int batches = 0;            ///< batches of gap plans (each planned at once on `threads` threads)
  double heuristic_move = 0;  ///< the heuristic's centroid move per step used (m)
};

/// The gaps already planned on one terrain, by start stance and target (centre, radius and
/// stance) to 1 mm: reused across searches on it (the server keeps one per terrain). Not
/// thread-safe.
class GapCache {
 public:
  /// The cached plan, or none.
  const GapPlan* Find(const Stance& from, const GapTarget& to) const;
  void Put(const Stance& from, const GapTarget& to, GapPlan plan);
  std::size_t size() const { return plans_.size(); }

 private:
  using Key = std::vector<int64_t>;
  static Key MakeKey(const Stance& from, const GapTarget& to);
  std::map<Key, GapPlan> plans_;
};

/// Best-first search (A* with lazily planned edges: an edge enters the queue with an optimistic
/// cost, the planner fills it when it is first taken, and it goes back with its true cost) from
/// `start` to the goal centroid `goal` over the usable `steps`. An edge into a step costs the
/// planned filler steps times planned_cost plus the step's own cost, plus, with no filler, its
/// mismatch cost (SearchParams::mismatch_cost); the edge into the goal costs its filler. A step's
/// successors are its `neighbours` nearest starts and its `next`; from an end that is not plannable
/// only those it joins. Gaps are planned in batches (SearchParams::batch_gaps, on
/// SearchParams::threads threads). `cache` (may be null) keeps and supplies the gap plans.
/// Deterministic for a deterministic filler, whatever the number of threads.
SearchResult SearchPath(const Stance& start, const Eigen::Vector2d& goal,
                        const std::vector<GraphStep>& steps, const GapFiller& filler,
                        const SearchParams& params = {}, GapCache* cache = nullptr);

}  // namespace trajlib::dog::transfer
