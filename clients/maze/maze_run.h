// The marble-maze trial loop of trajlib-maze: state from a MazeDriver, action from the server's
// policy, stall and failure handling with feedback and library growth (thesis 3.3.1).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/progress.h"
#include "drivers/maze/cspace_grid.h"
#include "drivers/maze/layout.h"
#include "drivers/maze/simulator.h"
#include "drivers/maze/trace.h"
#include "idl/status.h"
#include "records.pb.h"

namespace trajlib::maze_client {

/// The force noise (N per m/s of speed, SimParams::noise) trajlib-maze uses unless told
/// otherwise. The requirement: following the single first trajectory, with no growth, fails at
/// least half of the starts on brio-8-holes. Every noise measured meets it (the planned path
/// grazes walls and holes and the smallest deviation changes a bounce), so it does not pin the
/// value down; 0.01 (1-3 mN at the typical 0.1-0.3 m/s, against the planner's 7 mN) keeps the
/// marble near its plans, as in thesis fig 3.7, while only a grown library gets it to the goal
/// (measured with trajlib-maze; see tests/experiments/RESULTS.md).
inline constexpr double kDefaultNoise = 0.01;

/// The tracking gains a library created by a maze run gets unless told otherwise: a 0.375 Hz
/// loop damped at 0.7 for the 8.4 g marble (N per m, N per m/s). Chosen by measurement
/// (exp-maze-learning on maze A and maze B, exp-maze-sweep on generated mazes; see
/// tests/experiments/RESULTS.md): it learns better on every board measured, while the first
/// trajectory alone still fails most of maze A's starts.
inline constexpr double kDefaultTrackingKp = 0.047;
inline constexpr double kDefaultTrackingKd = 0.028;

/// How a run behaves. The defaults are the thesis's where it gives numbers.
struct RunOptions {
  std::string library;  ///< the library's name on the server
  /// Trajectories from random states near the first path when a library starts empty.
  uint32_t extra = 5;
  /// Seed of the initial growth's random states (and, via StartSeed, of each start's noise).
  uint64_t seed = 1;
  /// Whether stalls and failures ask the server for new trajectories.
  bool growth = true;
  /// Whether trial outcomes are reported (stalls and failures discount the segments used).
  /// Off and without growth, the library is followed exactly as it is: the baseline.
  bool feedback = true;
  /// A trial that has not reached the goal after this many steps has failed (70 s at 30 Hz).
  int max_steps = 2100;
  /// Pace the loop at the driver's period instead of running as fast as the server answers.
  bool realtime = false;
  /// Per-plan time limit sent with growth requests (s); 0 lets the server choose.
  double plan_time_s = 0;
  /// Stall: less than `stall_progress` m of progress along the distance field over the last
  /// `stall_steps` steps (1 s at 30 Hz; 5 mm). stall_steps 0: no stall detection.
  int stall_steps = 30;
  double stall_progress = 0.005;
  /// After a failure, growth is asked from every `backup_stride`-th state of the last
  /// `failure_steps` steps, latest first, and the segments of the last `discount_steps` steps are
  /// discounted. 20 (0.67 s): the segments that led into the failure, not those of the
  /// approach that most trials share (chosen by exp-maze-learning; see
  /// tests/experiments/RESULTS.md).
  int failure_steps = 60;
  int discount_steps = 20;
  /// After a failure, plans asked for beyond the first (from states further back).
  uint32_t failure_extra = 0;
  int backup_stride = 3;
  /// Keep every period's state, action and segment in StartResult::trace (fig 3.7).
  bool trace = false;
  /// Model update (thesis 3.3.2): send each period's observed (state, action, next state) with
  /// the trial's feedback (even with `feedback` off, then without segments), and ask growth to
  /// plan on the simulator corrected by them. Periods that end in a hole or the goal are not
  /// sent: they end no state change the planner could use.
  bool model_update = false;
  /// Tracking feedback of a library this run creates (records::PolicyTracking, not in the
  /// thesis; MazeTracking): kp N per m of position and kd N per m/s of velocity error towards
  /// the answering segment's state, the force clipped to ±tracking_max_force (the ±0.007 N the
  /// A* plans with, 3.3.1). The default is kDefaultTrackingKp/Kd; both gains 0: the thesis's
  /// policy. A library that exists already keeps the tracking it was created with: with
  /// `tracking_given` Prepare() refuses a library whose gains differ (kFailedPrecondition),
  /// without it the library's own tracking answers.
  double tracking_kp = kDefaultTrackingKp;
  double tracking_kd = kDefaultTrackingKd;
  bool tracking_given = false;
  double tracking_max_force = 0.007;
  /// A person's progress line (a program's on a terminal): it ticks while the server grows the
  /// library (the initial growth, and after a stall or a failure). Null: none. Must outlive
  /// the run.
  client::Progress* progress = nullptr;
};

/// The maze's tracking gains (state x, y, dx, dy; action fx, fy): each force axis gets
/// kp (position error) + kd (velocity error) on its own axis, clipped to ±max_force.
records::PolicyTracking MazeTracking(double kp, double kd, double max_force);

/// "with tracking KP,KD (max F N)" or "without tracking", for messages about a library.
std::string DescribeTracking(const records::Library& library);

/// What the clients' `--tracking KP,KD` flag holds.
inline constexpr const char* kTrackingHelp =
    "tracking feedback of a library the run creates (not in the thesis): the answer's force "
    "gets KP N per m of position and KD N per m/s of velocity error towards the answering "
    "state, clipped to the 0.007 N the planner uses; 0.047,0.028 (the default) is a 0.375 Hz "
    "loop damped at 0.7 for the 8.4 g marble, 0,0 the thesis's policy (--no-tracking). Given, an "
    "existing library must have these gains; not given, its own answer";
inline constexpr const char* kNoTrackingHelp =
    "the thesis's policy: a library the run creates answers without tracking (--tracking 0,0)";
/// Sets run->tracking_kp/kd from the flag's numbers and run->tracking_given. kInvalidArgument
/// unless there are two finite numbers, neither negative.
Status SetTracking(const std::vector<double>& kp_kd, RunOptions* run);

/// How a trial ended.
enum class TrialEnd {
  kGoal,     ///< the marble reached the goal zone: success
  kHole,     ///< it fell into a hole
  kTimeout,  ///< RunOptions::max_steps passed
};

/// "goal", "hole", "timeout".
const char* TrialEndName(TrialEnd end);

/// What one start did.
struct StartResult {
  int index = 0;
  bool success = false;
  TrialEnd end = TrialEnd::kTimeout;
  int hole = -1;  ///< the hole's index in the layout, for kHole
  int steps = 0;  ///< control periods until the end
  int stalls = 0;
  uint32_t added = 0;        ///< trajectories the server added on this start's requests
  uint32_t discounted = 0;   ///< segments the server discounted on this start's feedback
  uint32_t observed = 0;     ///< with model update: transitions the server stored from this start
  uint64_t model_steps = 0;  ///< with model update: planner steps taken from observed changes
  int growth_timeouts = 0;   ///< growth requests that got no answer in time (they may land later)
  /// Per growth request of this start that was answered: the server's planning time divided by
  /// the plans it tried (s per plan).
  std::vector<double> plan_seconds;
  /// Distance to the goal through free space at the end (m); in a hole, where the field has
  /// none, the last value before it.
  double final_distance = 0;
  uint64_t library_trajectories = 0;  ///< of the library after this start
  uint64_t library_pairs = 0;
  /// With RunOptions::trace: the trial period by period (maze and library filled in).
  maze::TrialTrace trace;
};

/// What Prepare found and did.
struct PrepareResult {
  bool created = false;             ///< the library did not exist and was created
  bool initial_growth = false;      ///< it had no pairs and the initial growth was asked for
  client::GrowResult grow;          ///< of the initial growth, when there was one
  records::LibrarySummary summary;  ///< the library afterwards
};

/// Runs trials of one layout against one library over a Client. Not thread-safe (the Client
/// is not); the Client and the layout must outlive it, and the layout must pass ValidateLayout
/// (ParseLayout's do). Expected failures of the server or the wire are returned as Status; a
/// growth request that times out is counted, not fatal (the server may still add its trajectory
/// later).
class MazeRun {
 public:
  /// Receives lines that tell what the loop does (stalls, growth, feedback), for a log.
  using EventSink = std::function<void(const std::string&)>;

  MazeRun(client::Client& client, const maze::Layout& layout, RunOptions options,
          EventSink events = nullptr);
  MazeRun(const MazeRun&) = delete;
  MazeRun& operator=(const MazeRun&) = delete;

  /// Makes sure the library exists and can serve: creates it (robot maze, kind "trajectory",
  /// environment the layout's JSON, environment id the layout's name) when it does not exist,
  /// and asks for the initial growth (RunOptions::extra more, seeded) when it has no pairs.
  /// kFailedPrecondition when an existing library of that name is not a maze library or was
  /// made for another layout; the server's errors otherwise.
  StatusOr<PrepareResult> Prepare();

  /// Runs start `index`: resets `driver` to the layout's start at rest and steps it with the
  /// policy's actions until the goal, a hole or RunOptions::max_steps; handles stalls and the
  /// failure as thesis 3.3.1 says (feedback, then growth unless disabled).
  StatusOr<StartResult> RunStart(int index, maze::MazeDriver& driver);

  const maze::CSpaceGrid& grid() const { return grid_; }

 private:
  /// The progress measure: distance to the goal through free space, the last finite value
  /// when the marble's cell has none (so that a blocked cell reads as no progress).
  double Progress(const Eigen::Vector2d& position);
  /// Asks for growth from `states` (4 numbers each); counts a timeout instead of failing.
  Status GrowFrom(const std::vector<double>& states, uint32_t extra, const char* why,
                  StartResult* result);
  /// Reports the segments (with RunOptions::feedback) and the observations not sent yet (with
  /// RunOptions::model_update), in as many requests as the wire needs.
  Status SendFeedback(const std::vector<uint64_t>& segments, client::Outcome outcome,
                      const char* why, StartResult* result);
  void Event(const std::string& line) const;

  client::Client& client_;
  const maze::Layout& layout_;
  RunOptions options_;
  EventSink events_;
  maze::CSpaceGrid grid_;
  double last_progress_ = 0;
  // This start's observed transitions (maze::kObservationWidth numbers each), and how many
  // numbers of them have been sent.
  std::vector<double> observations_;
  size_t observations_sent_ = 0;
};

/// The seed of start `index`'s noise generator, derived from the run's seed so that every start
/// has a stream of its own and the same seed gives the same run.
uint64_t StartSeed(uint64_t seed, int index);

/// Successes in each complete block of 10 consecutive starts (fig 3.4's y axis).
std::vector<int> SuccessesPer10(const std::vector<StartResult>& results);

/// The distinct values of `ids`, in the order of first appearance.
std::vector<uint64_t> Distinct(const std::vector<uint64_t>& ids);

}  // namespace trajlib::maze_client
