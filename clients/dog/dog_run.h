// One LittleDog run over a terrain through the server (thesis 3.4): the robot-side loop behind
// `trajlib-dog run` and exp-dog-table31.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <ctime>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "clients/common/client.h"
#include "clients/common/progress.h"
#include "clients/dog/step_backups.h"
#include "clients/dog/step_repeats.h"
#include "drivers/dog/io/run_trace.h"
#include "drivers/dog/safety_monitor.h"
#include "drivers/dog/segmentation.h"
#include "drivers/dog/sim/behaviour_playback.h"
#include "drivers/dog/sim/dog_world.h"
#include "drivers/dog/sim/step_execution.h"
#include "idl/status.h"

namespace trajlib::dog {

/// How the next step is chosen (thesis 3.4.3).
enum class RunMode {
  /// The baseline: one plan from the server, executed step by step; replanned when the safety
  /// monitor objects to the next step or the plan ends short of the goal.
  kSequential,
  /// The step library (3.4.2): after every step the policy query on the library with the four
  /// measured feet; the server plans (and the plan joins the library) only when the chosen step
  /// is unsafe or unreachable, gets the robot nowhere (StepRepeats::Refusal), or the library is
  /// empty. A library answer that is a demonstrated step (4.3, behaviour_record.h) is played
  /// back (sim::BehaviourPlayer); a library may hold both kinds.
  kLibrary,
};

/// "sequential" / "library".
const char* RunModeName(RunMode mode);
StatusOr<RunMode> ParseRunMode(const std::string& name);

struct DogRunOptions {
  RunMode mode = RunMode::kLibrary;
  /// Dog step or behaviour library on the server (both modes plan on its terrain).
  std::string library;
  std::string terrain;  ///< the terrain's name in the store (for the trace)
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  double goal_radius = 0.05;  ///< m; the feet's centroid within it counts as arrived
  /// Per planner invocation (s; 0: the server's default) and the steepest foothold (rad; 0: the
  /// server's default).
  double plan_time_s = 0;
  double max_slope = 0;
  /// 3.4.2 slow-down: a step chosen again while it is among the last `recent_steps` taken runs
  /// at `slow_speed` of the maximum speeds. A step is its leg and foothold (to 1 cm), whichever
  /// plan it came from.
  int recent_steps = 4;
  double slow_speed = 0.6;
  /// 3.4.2 penalty: a step chosen more than `max_repeats` times in one run gets a penalty on
  /// the server so that the second-best step is taken from there next time. When that step
  /// comes back anyway (another plan's, to the same foothold) the foot is stuck: the client
  /// plans from where it stands.
  int max_repeats = 2;
  /// A library step that would move its foot less than this (m) makes no progress unless it is
  /// the next step of the plan being followed (a step in place): the client plans instead.
  double min_library_move = 0.005;
  /// When the robot falls during a library step, that step gets the same penalty from the stance
  /// it was chosen from, so that later runs take the second-best there (or plan).
  bool penalize_falls = true;
  /// When the planner finds no plan from where the robot stands, the last step is undone (its
  /// foot goes back to the foothold it came from, checked like any step; StepBackups) and the
  /// planner is asked again from there; at most this many steps in a row (0: the run ends
  /// there).
  int max_backups = 2;
  /// The run gives up after this many steps, planner invocations or simulated seconds.
  int max_steps = 300;
  int max_invocations = 40;
  double time_limit_s = 300;
  /// A single step that has not completed after this long (s) ends the run.
  double step_timeout_s = 20;
  /// After a step the four feet are measured once all are in contact, or after this long (s):
  /// a foot still in the air (landed late, or lifted by a tilt) is no stance to look up or plan
  /// from.
  double contact_wait_s = 0.5;
  /// The longest horizontal move (m) of a foot the client accepts from the library: beyond it
  /// the step counts as unreachable (the footstep planner's max_step_length).
  double max_step_length = 0.2;
  /// Reachability of a step: its target within the planner's reach (BodyPoseParams), the three
  /// feet that stay within this distance (m) of their pitch joints (nearly a straight leg, as
  /// the planner accepts for a measured start).
  double standing_leg_extension = 0.175;
  SafetyLimits safety;  ///< the monitor of 3.4.1
  sim::StepParams step;
  /// Demonstrated steps (library mode). One is played when the measured feet are within this
  /// sum of the four foot distances (m) of its recorded start (the policy query's metric):
  /// further off, its recorded motion is no longer about this stance and the client plans.
  /// The monitor and the reachability check are for planner steps and do not apply: a
  /// demonstration is trusted where it was recorded (a demonstrated gap crossing falls forward
  /// onto a leg, which the monitor refuses). Nor is a behaviour slowed (it plays at the
  /// recorded pace); the repeat count and penalty apply as to planner steps (its leg the first
  /// moving one, its foothold where that foot ended in the recording), and one is never played
  /// twice in a row: answered again right after it was played, it got the robot nowhere, and
  /// the client plans from there.
  double max_behaviour_distance = 0.12;
  /// Right after a demonstrated step, its recorded successor (the next step of the same
  /// demonstration: the segment with the next index) is taken instead of the policy query's
  /// answer when it starts at most this much (m, the four-foot metric) further from the measured
  /// feet than the answer does, and within max_behaviour_distance. The demonstration's order is
  /// what the library was built from; on 3 cm steps the stances of a step and the one after next
  /// are within a centimetre of each other in the metric, and the nearest one can skip a step.
  /// Negative: always the query's answer (nearest neighbour only). Planner steps are never
  /// affected (only a behaviour has a recorded successor).
  double successor_margin = 0.03;
  sim::BehaviourPlaybackParams playback;
  /// A demonstrated step played right after another (nothing executed in between) continues
  /// the previous one's body-controller integrators (sim::BehaviourPlayer::Create); false: each
  /// starts from zero.
  bool carry_playback_integrators = true;
  /// After a demonstrated step's last row, a foot not yet in contact is brought down by the
  /// player holding that row (at most contact_wait_s) rather than by the step executor, which
  /// would hold it where it hovers; false: the executor waits for it (WaitForContact).
  bool hold_last_row = true;
  bool bumpers = true;        ///< appendix E virtual bumpers
  double settle_time = 0.2;   ///< s standing before the first step
  bool record_trace = false;  ///< fill DogRunResult::trace.body (every 0.1 s)
  /// A person's progress line (trajlib-dog run on a terminal): the steps taken and the distance
  /// left, and a tick while the server plans. Null: none. Must outlive the run.
  client::Progress* progress = nullptr;
};

struct DogRunResult {
  bool reached = false;
  bool fell = false;
  std::string end;  ///< "goal", "fell", "no-plan", "step-timeout", "step-limit", "time-limit", ...
  int planner_invocations = 0;
  double planning_time_s = 0;   ///< the server's planning time, summed
  double execution_time_s = 0;  ///< simulated time from the first step to the end
  int steps = 0;                ///< steps executed
  int behaviours = 0;           ///< of which demonstrated steps played back (library mode)
  int steps_skipped = 0;        ///< library: steps of a plan jumped over (3.4.3)
  int unsafe = 0;  ///< steps rejected: the monitor, reachability, or (library) no progress
  std::vector<std::string> rejections;  ///< why, one line each (SafetyVerdict::ToString, ...)
  int slowed = 0;                       ///< steps executed slowly (chosen again among the last few)
  int penalties = 0;                    ///< steps penalised for being chosen too often
  uint64_t fall_penalized = 0;          ///< the library step penalised for a fall (0: none)
  int backups = 0;                      ///< steps undone because no plan was found (max_backups)
  double contact_wait_s = 0;            ///< time spent waiting for all feet to touch down, summed
  double cpu_s = 0;
  DogRunTrace trace;  ///< steps always; body samples with record_trace
};

/// One run of the dog in a world, from where it stands to the goal, asking the server for steps
/// as DogRunOptions::mode says. Not thread-safe (the Client is not); the Client and the world
/// must outlive it. The loop's state (the last plan, the repeat and back-up bookkeeping, the
/// result so far) lives here, so a DogRun runs once.
class DogRun {
 public:
  /// `world` is Reset at the start already; nothing is asked of the server before Run.
  DogRun(client::Client& client, sim::DogWorld& world, DogRunOptions options);
  DogRun(const DogRun&) = delete;
  DogRun& operator=(const DogRun&) = delete;

  /// Runs the dog to the goal or the end of the run; call it once. In library mode the library's
  /// demonstrated steps are fetched first (Client::ExportLibrary) and kept by segment id. Errors
  /// only for what makes the run meaningless: the server unreachable, an unknown library or one
  /// that is not a dog library of 4-number actions (kind step or behaviour), a malformed
  /// demonstrated step in it, a start the planner rejects (its reason). A run that falls, times
  /// out or finds no plan is a result, with `end` saying which.
  StatusOr<DogRunResult> Run();

 private:
  /// The step to take next and how it was chosen.
  struct Choice {
    Step step;
    uint64_t segment = 0;        ///< its library segment (0: none, and always in sequential mode)
    bool planned = false;        ///< the planner was asked while choosing it
    bool backing_up = false;     ///< it undoes the last step (StepBackups)
    bool slowed = false;         ///< chosen again among the last few: executed slowly (3.4.2)
    bool skipped_ahead = false;  ///< library: it jumps over steps of its plan
    /// A demonstrated step to play back (in behaviours_); `step` then stands for it: its first
    /// moving leg, from where that foot is to where it ended in the recording.
    const BehaviourStep* behaviour = nullptr;
  };

  /// kFailedPrecondition unless options_.library is a dog step or behaviour library; the
  /// server's errors.
  Status CheckLibrary();
  /// Library mode: adds the library's demonstrated steps (TrajectoryBehaviours) to behaviours_,
  /// replacing entries of the same segment in place (pointers into it stay valid); the server's
  /// errors, kInvalidArgument for a malformed one.
  Status LoadBehaviours();
  /// The trace's header: names, mode, seed, start pose, goal.
  void BeginTrace();
  /// Stands for options_.settle_time, then starts the step executor from the stance.
  void Settle();
  /// A body sample for the trace (with record_trace) when 0.1 s have passed since the last.
  void Sample();
  /// One command period of the executor in the world, sampled.
  void Advance();
  /// Why the run ends before a step from `measured`: "fell", "goal", "step-limit",
  /// "time-limit"; empty to go on.
  std::string EndBefore(const Stance& measured) const;
  /// One planner invocation from `stance`: true when a plan with steps came back (plan_ holds
  /// it); false when the invocations are used up or there is no plan (result_.end says why).
  /// Errors: the server gone, or its rejection of the first plan from the caller's start.
  StatusOr<bool> InvokePlanner(const Stance& stance);
  /// What the library (or the plan) offers from `measured` at this attempt, none when nothing;
  /// `*segment` gets the library answer's segment, `*behaviour` the demonstrated step it names
  /// (null for a planner step; its library trajectories are fetched again once when the segment
  /// is not among them). Errors: the server's, a malformed step, a behaviour segment the library
  /// does not hold.
  StatusOr<std::optional<Step>> Candidate(const Stance& measured, int attempt, uint64_t* segment,
                                          const BehaviourStep** behaviour);
  /// Right after a behaviour: its recorded successor in behaviours_ when it starts within
  /// max_behaviour_distance of `measured` and at most successor_margin further than the policy
  /// query's answer (`answer_distance`, m; infinity for none); behaviours_.end() otherwise.
  std::map<uint64_t, BehaviourStep>::const_iterator RecordedSuccessor(const Stance& measured,
                                                                      double answer_distance) const;
  /// Why the demonstrated step `b` (segment `segment`) is not played from `measured`; empty
  /// when it is (see DogRunOptions::max_behaviour_distance).
  std::string BehaviourRefusal(const BehaviourStep& b, const Step& as_step, uint64_t segment,
                               const Stance& measured) const;
  /// The step to take from `measured`: the library's or the plan's when acceptable, else the
  /// planner's, else one that backs up; none when the run ends here (result_.end says why).
  StatusOr<std::optional<Choice>> ChooseStep(const Stance& measured);
  /// After no plan from `measured`: the step that undoes the last one, when it is acceptable
  /// (result_.end is cleared then); none otherwise. Either way a rejection line says so.
  std::optional<Step> BackUp(const Stance& measured);
  /// 3.4.2 for a library step: sets choice->slowed and skipped_ahead, and penalises a step
  /// chosen too often on the server.
  void TakeRepeats(const Stance& measured, Choice* choice);
  /// The footsteps for the executor: `choice`'s and the probable next one, which shapes the
  /// body's path (B2 of appendix A).
  std::vector<sim::Footstep> FootstepsFor(const Choice& choice, const Stance& measured);
  /// Executes until the executor's step completes; false (result_.end "fell" or
  /// "step-timeout") when it did not.
  bool Execute(std::vector<sim::Footstep> steps);
  /// Plays `b` back to its last row (sim::BehaviourPlayer, from the joint angles commanded
  /// now), then restarts the step executor from the measured stance; false (result_.end "fell",
  /// "step-timeout" after its duration plus step_timeout_s, or "behaviour: <why>" when the
  /// player refuses it) when it did not complete.
  bool Play(const BehaviourStep& b);
  /// Holds the pose until all four feet touch down, at most options_.contact_wait_s.
  void WaitForContact();
  /// Books a completed step: counts, back-ups, the plan's next step, the trace.
  void Took(const Choice& choice);
  /// The run's end: the fall penalty, times and the trace's summary.
  void Finish(std::clock_t c0);

  client::Client& client_;
  sim::DogWorld& world_;
  const DogRunOptions options_;
  const bool library_mode_;
  DogRunResult result_;
  std::optional<sim::StepExecutor> executor_;  ///< from Settle on
  double t0_ = 0;                              ///< world time of the first step (s)
  double dt_ = 0;                              ///< the world's command period (s)
  double next_sample_ = 0;                     ///< trace time of the next body sample (s)
  std::vector<Step> plan_;                     ///< the last plan the server returned
  size_t plan_next_ = 0;                       ///< sequential: the plan's next step
  StepRepeats repeats_;
  uint64_t plan_trajectory_ = 0;  ///< library mode: the last plan's trajectory in the library
  uint64_t executing_ = 0;        ///< the library segment of the step last begun (0: none)
  Stance executing_from_;         ///< the stance it was chosen from
  Leg last_leg_ = kHL;            ///< so that the first step is FL's, the crawl's first
  StepBackups backups_;
  bool plan_first_ = false;  ///< after a back-up: ask the planner before the library
  /// Library mode: the library's demonstrated steps by segment id.
  std::map<uint64_t, BehaviourStep> behaviours_;
  uint64_t last_behaviour_ = 0;  ///< the segment of the behaviour just played (0: none)
  /// The body-controller integrators the last played behaviour ended with; zero once anything
  /// else has commanded the joints since (a planner step, the wait for contact).
  Vector12d playback_integrators_ = Vector12d::Zero();
};

}  // namespace trajlib::dog
