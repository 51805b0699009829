// One LittleDog run through the server (see dog_run.h).
#include "clients/dog/dog_run.h"

#include <cmath>
#include <ctime>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "clients/dog/step_backups.h"
#include "clients/dog/step_repeats.h"
#include "drivers/dog/body_pose.h"
#include "drivers/dog/sim/virtual_bumpers.h"
#include "drivers/dog/step_record.h"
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

StatusOr<DogRunResult> RunDog(client::Client& client, sim::DogWorld& world,
                              const DogRunOptions& o) {
  const std::clock_t c0 = std::clock();
  TRAJLIB_ASSIGN_OR_RETURN(records::LibrarySummary summary, client.GetLibrary(o.library));
  if (summary.library().robot() != records::ROBOT_DOG ||
      summary.library().action_dim() != static_cast<uint32_t>(kStepActionDim)) {
    return Status::FailedPrecondition("library '" + o.library + "' is not a dog step library");
  }
  const bool library_mode = o.mode == RunMode::kLibrary;
  DogRunResult r;
  DogRunTrace& trace = r.trace;
  trace.terrain = o.terrain;
  trace.library = o.library;
  trace.mode = RunModeName(o.mode);
  trace.seed = world.options().seed;
  const Eigen::Isometry3d start_pose = world.TrueTrunk().pose;
  trace.start = {start_pose.translation().x(), start_pose.translation().y(), Yaw(start_pose)};
  trace.goal = o.goal;
  trace.goal_radius = o.goal_radius;

  while (world.time() < o.settle_time - 1e-9) world.Step();
  const double t0 = world.time();
  const double dt = world.command_period();
  const Heightmap& terrain = world.terrain();
  sim::StepExecutor executor(terrain, o.step);
  if (o.bumpers) {
    StatusOr<sim::VirtualBumpers> vb = sim::VirtualBumpers::Create(terrain);
    if (vb.ok()) executor.SetBumpers(std::make_shared<const sim::VirtualBumpers>(std::move(*vb)));
  }
  executor.Start(world.Trunk().pose, world.FootPositions(), {});
  double next_sample = 0;
  auto sample = [&] {
    if (!o.record_trace || world.time() - t0 < next_sample - 1e-9) return;
    const Eigen::Isometry3d pose = world.TrueTrunk().pose;
    trace.body.push_back({world.time() - t0, pose.translation(), Yaw(pose)});
    next_sample += 0.1;
  };
  sample();

  std::vector<Step> plan;  // the last plan the server returned
  size_t plan_next = 0;    // sequential: the plan's next step
  StepRepeatParams repeat_params;
  repeat_params.recent_steps = o.recent_steps;
  repeat_params.max_repeats = o.max_repeats;
  repeat_params.min_move = o.min_library_move;
  StepRepeats repeats(repeat_params);
  uint64_t plan_trajectory = 0;  // library mode: the last plan's trajectory in the library
  uint64_t executing = 0;        // the library segment of the step last begun (0: none)
  Stance executing_from;         // the stance it was chosen from
  Leg last_leg = kHL;            // so that the first step is FL's, the crawl's first
  StepBackups backups(o.max_backups);
  bool plan_first = false;  // after a back-up: ask the planner before the library

  // One planner invocation from `stance`: true when a plan with steps came back.
  auto invoke_planner = [&](const Stance& stance) -> StatusOr<bool> {
    if (r.planner_invocations >= o.max_invocations) return false;
    client::FootstepQuery q;
    q.start.assign(stance.feet.data(), stance.feet.data() + kStepStateDim);
    q.goal_x = o.goal.x();
    q.goal_y = o.goal.y();
    q.goal_radius = o.goal_radius;
    // The crawl order is fixed, but where the measured stance begins it is the planner's
    // choice: after a slip the leg next in order may have no safe step at all.
    q.first_leg =
        r.planner_invocations == 0 && r.steps == 0 ? static_cast<int>(NextInCrawl(last_leg)) : -1;
    q.time_limit_s = o.plan_time_s;
    q.max_slope = o.max_slope;
    q.add = library_mode;
    StatusOr<client::FootstepResult> res = client.PlanFootsteps(o.library, q);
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
    trace.plan_seconds.push_back(res->planning_s);
    plan = StepsOf(res->steps, stance);
    plan_trajectory = res->trajectory;
    plan_next = 0;
    if (plan.empty()) r.end = "no-plan: " + res->planner_status + " " + res->message;
    return !plan.empty();
  };

  while (true) {
    const Stance measured(world.FootPositions());
    if (world.fallen()) {
      r.end = "fell";
      break;
    }
    if (AtGoal(measured, o.goal, o.goal_radius)) {
      r.end = "goal";
      break;
    }
    if (r.steps >= o.max_steps) {
      r.end = "step-limit";
      break;
    }
    if (world.time() - t0 >= o.time_limit_s) {
      r.end = "time-limit";
      break;
    }

    // Choose the step: from the library (or the plan), planning when there is none acceptable.
    std::optional<Step> step;
    uint64_t segment = 0;
    bool planned = false;
    bool rejected = false;
    for (int attempt = 0; attempt < 2 && !step; ++attempt) {
      std::optional<Step> candidate;
      if (plan_first && attempt == 0) {
        // just backed up: the library would answer with the step just undone
      } else if (library_mode) {
        StatusOr<client::PolicyResult> q = client.Query(o.library, Numbers(measured));
        if (q.ok()) {
          StatusOr<Step> s = StepFromAction(q->action, measured);
          if (!s.ok()) return s.status().WithContext("library '" + o.library + "'");
          candidate = *s;
          segment = q->segment;
        } else if (q.status().code() != StatusCode::kFailedPrecondition) {
          return q.status();  // an empty library is FailedPrecondition: plan
        }
      } else if (plan_next < plan.size()) {
        candidate = plan[plan_next];
        candidate->from = measured.foot(candidate->leg);
      }
      std::string why;
      if (candidate && library_mode) why = repeats.Refusal(*candidate, segment, measured);
      if (candidate && why.empty() && Acceptable(terrain, measured, *candidate, o, &why)) {
        step = candidate;
        break;
      }
      if (candidate && !rejected) {
        ++r.unsafe;
        r.rejections.push_back("step " + std::to_string(r.steps) + " " +
                               std::string(LegName(candidate->leg)) + ": " + why);
        rejected = true;
      }
      if (attempt == 1) break;
      TRAJLIB_ASSIGN_OR_RETURN(bool got, invoke_planner(measured));
      if (!got) break;
      planned = true;
    }
    if (!step && planned && !plan.empty()) {
      // The planner checked its first step from exactly this stance; take it even where the
      // client's own check, on measured feet, disagrees at the margin.
      step = plan.front();
      segment = library_mode && plan_trajectory != 0 ? SegmentId(plan_trajectory, 0) : 0;
      plan_next = 0;
    }
    bool backing_up = false;
    if (!step && r.end.rfind("no-plan:", 0) == 0) {
      // No plan from here: undo the last step and plan from the stance before it.
      std::optional<Step> back = backups.Next(measured);
      std::string why;
      if (back && Acceptable(terrain, measured, *back, o, &why)) {
        step = back;
        segment = 0;
        backing_up = true;
        r.rejections.push_back("step " + std::to_string(r.steps) + " " +
                               std::string(LegName(back->leg)) + ": backed up (" + r.end + ")");
        r.end.clear();
      } else if (back) {
        r.rejections.push_back("step " + std::to_string(r.steps) + " " +
                               std::string(LegName(back->leg)) + ": no back-up: " + why);
      }
    }
    plan_first = false;
    if (!step) {
      if (r.end.empty()) r.end = "no-plan";
      break;
    }

    // 3.4.2: slow down a step chosen again among the last few; penalise one chosen too often.
    bool slowed = false;
    bool skipped_ahead = false;
    if (library_mode && segment != 0) {
      const StepRepeatDecision d = repeats.Take(*step, segment);
      slowed = d.slow;
      if (d.penalize) {
        StatusOr<double> p = client.PenalizeRepeated(o.library, segment, Numbers(measured));
        if (p.ok()) ++r.penalties;
      }
      r.steps_skipped += d.skipped;
      skipped_ahead = d.skipped > 0;
    }
    if (slowed) ++r.slowed;

    // The probable next step shapes the body's path (B2 of appendix A).
    std::vector<sim::Footstep> steps = {{step->leg, step->to, slowed ? o.slow_speed : 1.0}};
    const Stance after = Apply(measured, *step);
    if (library_mode) {
      StatusOr<client::PolicyResult> q = client.Query(o.library, Numbers(after));
      if (q.ok()) {
        StatusOr<Step> next = StepFromAction(q->action, after);
        if (next.ok() && next->leg != step->leg) steps.push_back({next->leg, next->to});
      }
    } else if (plan_next + 1 < plan.size()) {
      steps.push_back({plan[plan_next + 1].leg, plan[plan_next + 1].to});
    }

    executing = library_mode ? segment : 0;
    executing_from = measured;
    executor.Continue(std::move(steps));
    const int index = executor.step_index();
    const double began = world.time();
    while (executor.step_index() == index && !world.fallen() &&
           world.time() - began < o.step_timeout_s) {
      world.SetDesiredJoints(executor.Update(world.Trunk().pose, world.JointAngles(), dt));
      world.Step();
      sample();
    }
    if (executor.step_index() == index) {
      r.end = world.fallen() ? "fell" : "step-timeout";
      break;
    }
    const double landed = world.time();
    auto all_down = [&] {
      for (bool c : world.FootContacts()) {
        if (!c) return false;
      }
      return true;
    };
    // Hold the pose (not the probable next step's stance phase, which may lift its foot) while
    // waiting.
    if (!all_down()) executor.Continue({});
    while (!all_down() && !world.fallen() && world.time() - landed < o.contact_wait_s) {
      world.SetDesiredJoints(executor.Update(world.Trunk().pose, world.JointAngles(), dt));
      world.Step();
      sample();
    }
    r.contact_wait_s += world.time() - landed;
    ++r.steps;
    if (backing_up) {
      backups.BackedUp();
      r.backups = backups.total();
      plan_first = true;
      plan.clear();  // sequential: the plan's next step was for the stance undone
    } else {
      backups.Took(step->leg, executing_from.foot(step->leg));
      if (!library_mode) ++plan_next;
    }
    last_leg = step->leg;
    DogRunTrace::TakenStep taken;
    taken.time = world.time() - t0;
    taken.leg = step->leg;
    taken.target = step->to;
    taken.landed = world.FootPositions().segment<3>(3 * step->leg);
    taken.segment = segment;
    taken.slowed = slowed;
    taken.planned = planned;
    taken.skipped_ahead = skipped_ahead;
    trace.steps.push_back(taken);
  }
  r.fell = world.fallen();
  r.reached = r.end == "goal" && !r.fell;
  // A library step the robot fell on is penalised as one chosen too often (3.4.2): from where
  // it was chosen the second-best is taken next time, so later runs do not fall the same way.
  if (library_mode && r.fell && o.penalize_falls && executing != 0) {
    StatusOr<double> p = client.PenalizeRepeated(o.library, executing, Numbers(executing_from));
    if (p.ok()) r.fall_penalized = executing;
  }
  r.execution_time_s = world.time() - t0;
  trace.reached = r.reached;
  trace.fell = r.fell;
  trace.execution_time_s = r.execution_time_s;
  r.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return r;
}

}  // namespace trajlib::dog
