// One LittleDog run through the server (see dog_run.h).
#include "clients/dog/dog_run.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "clients/dog/step_backups.h"
#include "clients/dog/step_repeats.h"
#include "drivers/dog/behaviour_record.h"
#include "drivers/dog/body_pose.h"
#include "drivers/dog/sim/virtual_bumpers.h"
#include "drivers/dog/step_record.h"
#include "idl/plural.h"
#include "idl/segment_id.h"

namespace trajlib::dog {
namespace {

std::span<const double> Numbers(const Stance& s) {
  return std::span<const double>(s.feet.data(), kStepStateDim);
}

bool AtGoal(const Stance& s, const Eigen::Vector2d& goal, double radius) {
  return (Centroid(s).head<2>() - goal).norm() <= radius;
}

double Yaw(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d r = pose.linear();
  return std::atan2(r(1, 0), r(0, 0));
}

// Whether `step` may be taken from the measured stance: no longer than the planner's steps,
// the safety monitor of 3.4.1, and every foot reachable from the body pose the stance after the
// step implies. `why` says what failed.
bool Acceptable(const Heightmap& terrain, const Stance& measured, const Step& step,
                const DogRunOptions& o, std::string* why) {
  const double move = (step.to.head<2>() - measured.foot_xy(step.leg)).norm();
  if (move > o.max_step_length) {
    *why = "unreachable: the foot would move " + std::to_string(move) + " m";
    return false;
  }
  const SafetyVerdict verdict = CheckStep(measured, step, o.safety);
  if (!verdict.safe()) {
    *why = verdict.ToString();
    return false;
  }
  // The new foothold within the planner's conservative reach; the feet that stay where they
  // are (measured) within the leg's physical reach.
  const Stance after = Apply(measured, step);
  const Eigen::Isometry3d body = ImpliedBodyPose(terrain, after);
  if (!Reachable(body, step.leg, step.to)) {
    *why = "unreachable: the " + std::string(LegName(step.leg)) + " target from the body";
    return false;
  }
  BodyPoseParams standing;
  standing.max_leg_extension = o.standing_leg_extension;
  const Status reach = CheckReachable(body, after, standing);
  if (!reach.ok()) {
    *why = "unreachable: " + reach.message();
    return false;
  }
  return true;
}

bool AllFeetDown(const sim::DogWorld& world) {
  for (bool c : world.FootContacts()) {
    if (!c) return false;
  }
  return true;
}

// The step that stands for a behaviour in the repeat and back-up bookkeeping and the trace: its
// first moving leg, from where that foot is to where it ended in the recording.
Step BehaviourAsStep(const BehaviourStep& b, const Stance& measured) {
  Leg leg = kFL;
  for (Leg l : kAllLegs) {
    if (b.moving[l]) {
      leg = l;
      break;
    }
  }
  Step step;
  step.leg = leg;
  step.from = measured.foot(leg);
  step.to = b.end.foot(leg);
  return step;
}

std::vector<Step> StepsOf(const std::vector<double>& numbers, const Stance& start) {
  std::vector<Step> steps;
  Stance stance = start;
  for (size_t i = 0; i + kStepActionDim <= numbers.size(); i += kStepActionDim) {
    StatusOr<Step> s = StepFromAction(std::span<const double>(&numbers[i], kStepActionDim), stance);
    if (!s.ok()) break;  // the server sends well-formed steps
    steps.push_back(*s);
    stance = Apply(stance, *s);
  }
  return steps;
}

}  // namespace

const char* RunModeName(RunMode mode) {
  return mode == RunMode::kSequential ? "sequential" : "library";
}

StatusOr<RunMode> ParseRunMode(const std::string& name) {
  if (name == "sequential") return RunMode::kSequential;
  if (name == "library") return RunMode::kLibrary;
  return Status::InvalidArgument("unknown mode '" + name + "' (sequential, library)");
}

DogRun::DogRun(client::Client& client, sim::DogWorld& world, DogRunOptions options)
    : client_(client),
      world_(world),
      options_(std::move(options)),
      library_mode_(options_.mode == RunMode::kLibrary),
      repeats_(StepRepeatParams{.recent_steps = options_.recent_steps,
                                .max_repeats = options_.max_repeats,
                                .min_move = options_.min_library_move}),
      backups_(options_.max_backups) {}

StatusOr<DogRunResult> DogRun::Run() {
  const std::clock_t c0 = std::clock();
  TRAJLIB_RETURN_IF_ERROR(CheckLibrary());
  if (library_mode_) TRAJLIB_RETURN_IF_ERROR(LoadBehaviours());
  BeginTrace();
  Settle();
  while (true) {
    const Stance measured(world_.FootPositions());
    if (std::string end = EndBefore(measured); !end.empty()) {
      result_.end = std::move(end);
      break;
    }
    // Choose the step: from the library (or the plan), planning when there is none acceptable.
    TRAJLIB_ASSIGN_OR_RETURN(std::optional<Choice> choice, ChooseStep(measured));
    if (!choice) break;
    TakeRepeats(measured, &*choice);
    std::vector<sim::Footstep> steps = FootstepsFor(*choice, measured);
    executing_ = library_mode_ ? choice->segment : 0;
    executing_from_ = measured;
    last_behaviour_ = choice->behaviour != nullptr ? choice->segment : 0;
    if (choice->behaviour != nullptr ? !Play(*choice->behaviour) : !Execute(std::move(steps))) {
      break;
    }
    WaitForContact();
    Took(*choice);
  }
  Finish(c0);
  return std::move(result_);
}

Status DogRun::CheckLibrary() {
  TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary summary, client_.GetLibrary(options_.library));
  if (summary.library().robot() != records::ROBOT_DOG ||
      summary.library().action_dim() != static_cast<uint32_t>(kStepActionDim)) {
    return Status::FailedPrecondition("library '" + options_.library +
                                      "' is not a dog step or behaviour library");
  }
  return Status::Ok();
}

Status DogRun::LoadBehaviours() {
  TRAJLIB_ASSIGN_OR_RETURN(const records::LibraryFile file,
                           client_.ExportLibrary(options_.library));
  // Entries are replaced in place, never erased: a pointer into behaviours_ stays valid.
  for (const records::Trajectory& t : file.trajectories()) {
    if (t.behaviours_size() == 0) continue;  // planner steps
    StatusOr<std::vector<BehaviourStep>> steps = TrajectoryBehaviours(t);
    if (!steps.ok()) {
      return steps.status().WithContext("library '" + options_.library + "' trajectory " +
                                        std::to_string(t.id()));
    }
    for (size_t i = 0; i < steps->size(); ++i) {
      behaviours_.insert_or_assign(SegmentId(t.id(), static_cast<uint32_t>(i)),
                                   std::move((*steps)[i]));
    }
  }
  return Status::Ok();
}

void DogRun::BeginTrace() {
  DogRunTrace& trace = result_.trace;
  trace.terrain = options_.terrain;
  trace.library = options_.library;
  trace.mode = RunModeName(options_.mode);
  trace.seed = world_.options().seed;
  const Eigen::Isometry3d start_pose = world_.TrueTrunk().pose;
  trace.start = {start_pose.translation().x(), start_pose.translation().y(), Yaw(start_pose)};
  trace.goal = options_.goal;
  trace.goal_radius = options_.goal_radius;
}

void DogRun::Settle() {
  while (world_.time() < options_.settle_time - 1e-9) world_.Step();
  t0_ = world_.time();
  dt_ = world_.command_period();
  executor_.emplace(world_.terrain(), options_.step);
  if (options_.bumpers) {
    StatusOr<sim::VirtualBumpers> vb = sim::VirtualBumpers::Create(world_.terrain());
    if (vb.ok()) executor_->SetBumpers(std::make_shared<const sim::VirtualBumpers>(std::move(*vb)));
  }
  executor_->Start(world_.Trunk().pose, world_.FootPositions(), {});
  Sample();
}

void DogRun::Sample() {
  if (!options_.record_trace || world_.time() - t0_ < next_sample_ - 1e-9) return;
  const Eigen::Isometry3d pose = world_.TrueTrunk().pose;
  result_.trace.body.push_back({world_.time() - t0_, pose.translation(), Yaw(pose)});
  next_sample_ += 0.1;
}

void DogRun::Advance() {
  world_.SetDesiredJoints(executor_->Update(world_.Trunk().pose, world_.JointAngles(), dt_));
  world_.Step();
  Sample();
}

std::string DogRun::EndBefore(const Stance& measured) const {
  if (world_.fallen()) return "fell";
  if (AtGoal(measured, options_.goal, options_.goal_radius)) return "goal";
  if (result_.steps >= options_.max_steps) return "step-limit";
  if (world_.time() - t0_ >= options_.time_limit_s) return "time-limit";
  return "";
}

StatusOr<bool> DogRun::InvokePlanner(const Stance& stance) {
  DogRunResult& r = result_;
  if (r.planner_invocations >= options_.max_invocations) return false;
  client::FootstepQuery q;
  q.start.assign(stance.feet.data(), stance.feet.data() + kStepStateDim);
  q.goal_x = options_.goal.x();
  q.goal_y = options_.goal.y();
  q.goal_radius = options_.goal_radius;
  // The crawl order is fixed, but where the measured stance begins it is the planner's
  // choice: after a slip the leg next in order may have no safe step at all.
  q.first_leg =
      r.planner_invocations == 0 && r.steps == 0 ? static_cast<int>(NextInCrawl(last_leg_)) : -1;
  q.time_limit_s = options_.plan_time_s;
  q.max_slope = options_.max_slope;
  q.add = library_mode_;
  if (options_.progress != nullptr) {
    options_.progress->Tick("step " + std::to_string(r.steps) + ": the server plans footsteps (" +
                            Plural(r.planner_invocations + 1, "invocation") + " so far)");
  }
  StatusOr<client::FootstepResult> res = client_.PlanFootsteps(options_.library, q);
  if (options_.progress != nullptr) options_.progress->EndTick();
  if (!res.ok() && (res.status().code() == StatusCode::kDeadlineExceeded ||
                    res.status().code() == StatusCode::kUnavailable)) {
    // The server is gone or unreachable: an error of the run, not a stance with no plan
    // (which would make the robot undo a step and wait again).
    return res.status().WithContext("footstep plan at step " + std::to_string(r.steps));
  }
  if (!res.ok()) {
    // The first plan is from the start the caller chose: its rejection is the caller's
    // error. Later ones come from where the run led; that ends the run.
    if (r.planner_invocations == 0 && r.steps == 0) return res.status();
    r.end = "no-plan: " + res.status().ToString();
    return false;
  }
  ++r.planner_invocations;
  r.planning_time_s += res->planning_s;
  r.trace.plan_seconds.push_back(res->planning_s);
  plan_ = StepsOf(res->steps, stance);
  plan_trajectory_ = res->trajectory;
  plan_next_ = 0;
  if (plan_.empty()) r.end = "no-plan: " + res->planner_status + " " + res->message;
  return !plan_.empty();
}

StatusOr<std::optional<Step>> DogRun::Candidate(const Stance& measured, int attempt,
                                                uint64_t* segment,
                                                const BehaviourStep** behaviour) {
  *behaviour = nullptr;
  if (plan_first_ && attempt == 0) {
    return std::optional<Step>();  // just backed up: the library would answer the step undone
  }
  if (library_mode_) {
    StatusOr<client::PolicyResult> q = client_.Query(options_.library, Numbers(measured));
    const bool answered_behaviour =
        q.ok() && !q->action.empty() && q->action[0] == kBehaviourActionLeg;
    std::map<uint64_t, BehaviourStep>::const_iterator found = behaviours_.end();
    if (answered_behaviour) {
      found = behaviours_.find(q->segment);
      if (found == behaviours_.end()) {
        // Uploaded since the run began: fetch the library's behaviours again, once.
        TRAJLIB_RETURN_IF_ERROR(LoadBehaviours());
        found = behaviours_.find(q->segment);
      }
      if (found == behaviours_.end()) {
        return Status::Internal("library '" + options_.library + "' answered behaviour segment " +
                                std::to_string(q->segment) + ", which it does not hold");
      }
    }
    if (attempt == 0 && (q.ok() || q.status().code() == StatusCode::kFailedPrecondition)) {
      const double answer = !q.ok()              ? std::numeric_limits<double>::infinity()
                            : answered_behaviour ? FootDistance(measured, found->second.start)
                                                 : q->distance;
      if (const auto next = RecordedSuccessor(measured, answer); next != behaviours_.end()) {
        *segment = next->first;
        *behaviour = &next->second;
        return std::optional<Step>(BehaviourAsStep(next->second, measured));
      }
    }
    if (answered_behaviour) {
      *segment = q->segment;
      *behaviour = &found->second;
      return std::optional<Step>(BehaviourAsStep(found->second, measured));
    }
    if (q.ok()) {
      StatusOr<Step> s = StepFromAction(q->action, measured);
      if (!s.ok()) return s.status().WithContext("library '" + options_.library + "'");
      *segment = q->segment;
      return std::optional<Step>(*s);
    }
    if (q.status().code() != StatusCode::kFailedPrecondition) {
      return q.status();  // an empty library is FailedPrecondition: plan
    }
    return std::optional<Step>();
  }
  if (plan_next_ >= plan_.size()) return std::optional<Step>();
  Step step = plan_[plan_next_];
  step.from = measured.foot(step.leg);
  return std::optional<Step>(step);
}

std::map<uint64_t, BehaviourStep>::const_iterator DogRun::RecordedSuccessor(
    const Stance& measured, double answer_distance) const {
  if (last_behaviour_ == 0 || options_.successor_margin < 0) return behaviours_.end();
  const auto next = behaviours_.find(
      SegmentId(SegmentTrajectory(last_behaviour_), SegmentIndex(last_behaviour_) + 1));
  if (next == behaviours_.end()) return next;
  const double off = FootDistance(measured, next->second.start);
  if (off > options_.max_behaviour_distance || off > answer_distance + options_.successor_margin) {
    return behaviours_.end();
  }
  return next;
}

std::string DogRun::BehaviourRefusal(const BehaviourStep& b, const Step& as_step, uint64_t segment,
                                     const Stance& measured) const {
  if (segment == last_behaviour_) return "no progress: the behaviour just played is answered again";
  const double off = FootDistance(measured, b.start);
  if (off > options_.max_behaviour_distance) {
    char line[128];
    std::snprintf(line, sizeof line, "the behaviour starts %.3f m (four feet) from here", off);
    return line;
  }
  return repeats_.Refusal(as_step, segment, measured);
}

StatusOr<std::optional<DogRun::Choice>> DogRun::ChooseStep(const Stance& measured) {
  std::optional<Step> step;
  Choice choice;
  bool rejected = false;
  for (int attempt = 0; attempt < 2 && !step; ++attempt) {
    const BehaviourStep* behaviour = nullptr;
    TRAJLIB_ASSIGN_OR_RETURN(const std::optional<Step> candidate,
                             Candidate(measured, attempt, &choice.segment, &behaviour));
    std::string why;
    if (candidate && behaviour != nullptr) {
      why = BehaviourRefusal(*behaviour, *candidate, choice.segment, measured);
      if (why.empty()) {
        step = candidate;
        choice.behaviour = behaviour;
        break;
      }
      why = "behaviour: " + why;
    } else {
      if (candidate && library_mode_) why = repeats_.Refusal(*candidate, choice.segment, measured);
      if (candidate && why.empty() &&
          Acceptable(world_.terrain(), measured, *candidate, options_, &why)) {
        step = candidate;
        break;
      }
    }
    if (candidate && !rejected) {
      ++result_.unsafe;
      result_.rejections.push_back("step " + std::to_string(result_.steps) + " " +
                                   std::string(LegName(candidate->leg)) + ": " + why);
      rejected = true;
    }
    if (attempt == 1) break;
    TRAJLIB_ASSIGN_OR_RETURN(const bool got, InvokePlanner(measured));
    if (!got) break;
    choice.planned = true;
  }
  if (!step && choice.planned && !plan_.empty()) {
    // The planner checked its first step from exactly this stance; take it even where the
    // client's own check, on measured feet, disagrees at the margin.
    step = plan_.front();
    choice.segment = library_mode_ && plan_trajectory_ != 0 ? SegmentId(plan_trajectory_, 0) : 0;
    plan_next_ = 0;
  }
  if (!step && result_.end.rfind("no-plan:", 0) == 0) {
    // No plan from here: undo the last step and plan from the stance before it.
    step = BackUp(measured);
    if (step) {
      choice.segment = 0;
      choice.backing_up = true;
    }
  }
  plan_first_ = false;
  if (!step) {
    if (result_.end.empty()) result_.end = "no-plan";
    return std::optional<Choice>();
  }
  choice.step = *step;
  return std::optional<Choice>(choice);
}

std::optional<Step> DogRun::BackUp(const Stance& measured) {
  std::optional<Step> back = backups_.Next(measured);
  if (!back) return std::nullopt;
  const std::string prefix =
      "step " + std::to_string(result_.steps) + " " + std::string(LegName(back->leg));
  std::string why;
  if (!Acceptable(world_.terrain(), measured, *back, options_, &why)) {
    result_.rejections.push_back(prefix + ": no back-up: " + why);
    return std::nullopt;
  }
  result_.rejections.push_back(prefix + ": backed up (" + result_.end + ")");
  result_.end.clear();
  return back;
}

void DogRun::TakeRepeats(const Stance& measured, Choice* choice) {
  // 3.4.2: slow down a step chosen again among the last few; penalise one chosen too often.
  if (!library_mode_ || choice->segment == 0) return;
  const StepRepeatDecision d = repeats_.Take(choice->step, choice->segment);
  choice->slowed = d.slow && choice->behaviour == nullptr;  // a behaviour plays at its pace
  if (d.penalize) {
    StatusOr<double> p =
        client_.PenalizeRepeated(options_.library, choice->segment, Numbers(measured));
    if (p.ok()) ++result_.penalties;
  }
  result_.steps_skipped += d.skipped;
  choice->skipped_ahead = d.skipped > 0;
  if (choice->slowed) ++result_.slowed;
}

std::vector<sim::Footstep> DogRun::FootstepsFor(const Choice& choice, const Stance& measured) {
  const Step& step = choice.step;
  std::vector<sim::Footstep> steps = {
      {step.leg, step.to, choice.slowed ? options_.slow_speed : 1.0}};
  const Stance after = Apply(measured, step);
  if (library_mode_) {
    StatusOr<client::PolicyResult> q = client_.Query(options_.library, Numbers(after));
    if (q.ok()) {
      StatusOr<Step> next = StepFromAction(q->action, after);
      if (next.ok() && next->leg != step.leg) steps.push_back({next->leg, next->to});
    }
  } else if (plan_next_ + 1 < plan_.size()) {
    steps.push_back({plan_[plan_next_ + 1].leg, plan_[plan_next_ + 1].to});
  }
  return steps;
}

bool DogRun::Execute(std::vector<sim::Footstep> steps) {
  playback_integrators_.setZero();
  executor_->Continue(std::move(steps));
  const int index = executor_->step_index();
  const double began = world_.time();
  while (executor_->step_index() == index && !world_.fallen() &&
         world_.time() - began < options_.step_timeout_s) {
    Advance();
  }
  if (executor_->step_index() != index) return true;
  result_.end = world_.fallen() ? "fell" : "step-timeout";
  return false;
}

bool DogRun::Play(const BehaviourStep& b) {
  StatusOr<sim::BehaviourPlayer> player = sim::BehaviourPlayer::Create(
      b, world_.Trunk().pose, world_.desired_joints(), options_.playback, playback_integrators_,
      world_.FootPositions());
  playback_integrators_.setZero();
  if (!player.ok()) {
    result_.end = "behaviour: " + player.status().ToString();
    return false;
  }
  const double began = world_.time();
  const double timeout = player->duration() + options_.step_timeout_s;
  while (!player->done() && !world_.fallen() && world_.time() - began < timeout) {
    world_.SetDesiredJoints(player->Update(world_.Trunk().pose, world_.JointAngles(), dt_));
    world_.Step();
    Sample();
  }
  // A foot that bounced at the last row's touchdown (or lost contact) comes down on the last
  // row's targets, which put it where it was recorded: the player holds them, its body
  // controller running, until all four feet are down or contact_wait_s has passed. The step
  // executor would hold the foot where it hovers.
  if (player->done() && options_.hold_last_row) {
    const double ended = world_.time();
    while (!AllFeetDown(world_) && !world_.fallen() &&
           world_.time() - ended < options_.contact_wait_s) {
      world_.SetDesiredJoints(player->Update(world_.Trunk().pose, world_.JointAngles(), dt_));
      world_.Step();
      Sample();
    }
    result_.contact_wait_s += world_.time() - ended;
  }
  // The executor continues from where the behaviour left the robot (its last row held).
  executor_->Start(world_.Trunk().pose, world_.FootPositions(), {});
  if (player->done() && !world_.fallen()) {
    if (options_.carry_playback_integrators) playback_integrators_ = player->integrators();
    return true;
  }
  result_.end = world_.fallen() ? "fell" : "step-timeout";
  return false;
}

void DogRun::WaitForContact() {
  const double landed = world_.time();
  // Hold the pose (not the probable next step's stance phase, which may lift its foot) while
  // waiting.
  if (!AllFeetDown(world_)) {
    executor_->Continue({});
    playback_integrators_.setZero();  // the executor commands the joints from here
  }
  while (!AllFeetDown(world_) && !world_.fallen() &&
         world_.time() - landed < options_.contact_wait_s) {
    Advance();
  }
  result_.contact_wait_s += world_.time() - landed;
}

void DogRun::Took(const Choice& choice) {
  const Step& step = choice.step;
  ++result_.steps;
  if (choice.backing_up) {
    backups_.BackedUp();
    result_.backups = backups_.total();
    plan_first_ = true;
    plan_.clear();  // sequential: the plan's next step was for the stance undone
  } else {
    backups_.Took(step.leg, executing_from_.foot(step.leg));
    if (!library_mode_) ++plan_next_;
  }
  last_leg_ = step.leg;
  DogRunTrace::TakenStep taken;
  taken.time = world_.time() - t0_;
  taken.leg = step.leg;
  taken.target = step.to;
  taken.landed = world_.FootPositions().segment<3>(3 * step.leg);
  taken.segment = choice.segment;
  taken.slowed = choice.slowed;
  taken.planned = choice.planned;
  taken.skipped_ahead = choice.skipped_ahead;
  taken.behaviour = choice.behaviour != nullptr;
  if (taken.behaviour) ++result_.behaviours;
  result_.trace.steps.push_back(taken);
  if (options_.progress != nullptr) {
    const Vector12d feet = world_.FootPositions();
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (int f = 0; f < 4; ++f) centroid += 0.25 * feet.segment<2>(3 * f);
    char line[128];
    std::snprintf(line, sizeof line, "%s, %.2f m from the goal, %.1f s simulated",
                  Plural(result_.steps, "step").c_str(), (centroid - options_.goal).norm(),
                  taken.time);
    options_.progress->Show(line);
  }
}

void DogRun::Finish(std::clock_t c0) {
  DogRunResult& r = result_;
  r.fell = world_.fallen();
  r.reached = r.end == "goal" && !r.fell;
  // A library step the robot fell on is penalised as one chosen too often (3.4.2): from where
  // it was chosen the second-best is taken next time, so later runs do not fall the same way.
  if (library_mode_ && r.fell && options_.penalize_falls && executing_ != 0) {
    StatusOr<double> p =
        client_.PenalizeRepeated(options_.library, executing_, Numbers(executing_from_));
    if (p.ok()) r.fall_penalized = executing_;
  }
  r.execution_time_s = world_.time() - t0_;
  r.trace.reached = r.reached;
  r.trace.fell = r.fell;
  r.trace.execution_time_s = r.execution_time_s;
  r.trace.end = r.end;
  r.trace.end_position = world_.TrueTrunk().pose.translation();
  r.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

}  // namespace trajlib::dog
