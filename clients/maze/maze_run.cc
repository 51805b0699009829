// The marble-maze trial loop: policy queries, stall detection, feedback and growth requests.
#include "clients/maze/maze_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <span>
#include <thread>
#include <unordered_set>
#include <utility>

#include "idl/plural.h"

namespace trajlib::maze_client {
namespace {

using client::GrowMode;
using client::Outcome;

std::string Format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string DescribeGrowth(const client::GrowResult& g) {
  return Format(
      "%s added from %s (%s, %.2f s), %s", Plural(g.added, "trajectory", "trajectories").c_str(),
      Plural(g.tried, "plan").c_str(), g.planner_status.empty() ? "-" : g.planner_status.c_str(),
      g.planning_s, Plural(g.pairs, "pair").c_str());
}

}  // namespace

const char* TrialEndName(TrialEnd end) {
  switch (end) {
    case TrialEnd::kGoal:
      return "goal";
    case TrialEnd::kHole:
      return "hole";
    case TrialEnd::kTimeout:
      return "timeout";
  }
  return "?";
}

uint64_t StartSeed(uint64_t seed, int index) {
  // SplitMix64 of (seed, index): neighbouring starts and neighbouring seeds get unrelated
  // streams, which seed + index would not give a Mersenne Twister's first draws.
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (static_cast<uint64_t>(index) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::vector<int> SuccessesPer10(const std::vector<StartResult>& results) {
  std::vector<int> blocks;
  for (size_t b = 0; b + 10 <= results.size(); b += 10) {
    int n = 0;
    for (size_t i = b; i < b + 10; ++i) n += results[i].success ? 1 : 0;
    blocks.push_back(n);
  }
  return blocks;
}

std::vector<uint64_t> Distinct(const std::vector<uint64_t>& ids) {
  std::vector<uint64_t> out;
  std::unordered_set<uint64_t> seen;
  for (uint64_t id : ids) {
    if (seen.insert(id).second) out.push_back(id);
  }
  return out;
}

records::PolicyTracking MazeTracking(double kp, double kd, double max_force) {
  records::PolicyTracking t;
  // Rows fx and fy over (x, y, dx, dy).
  for (double g : {kp, 0.0, kd, 0.0, 0.0, kp, 0.0, kd}) t.add_gains(g);
  t.set_max_action(max_force);
  return t;
}

std::string DescribeTracking(const records::Library& library) {
  if (!library.has_tracking() || library.tracking().gains_size() == 0) return "without tracking";
  const auto& g = library.tracking().gains();
  // MazeTracking's layout: kp at (fx, x), kd at (fx, dx).
  if (library.robot() == records::ROBOT_MAZE && g.size() == 8) {
    return Format("with tracking %g,%g (max %g N)", g[0], g[2], library.tracking().max_action());
  }
  return "with tracking (" + Plural(g.size(), "gain") + ")";
}

Status SetTracking(const std::vector<double>& kp_kd, RunOptions* run) {
  if (kp_kd.size() != 2 || !std::isfinite(kp_kd[0]) || !std::isfinite(kp_kd[1]) || kp_kd[0] < 0 ||
      kp_kd[1] < 0) {
    return Status::InvalidArgument("--tracking takes KP,KD: two finite numbers, not negative");
  }
  run->tracking_kp = kp_kd[0];
  run->tracking_kd = kp_kd[1];
  run->tracking_given = true;
  return Status::Ok();
}

MazeRun::MazeRun(client::Client& client, const maze::Layout& layout, RunOptions options,
                 EventSink events)
    : client_(client),
      layout_(layout),
      options_(std::move(options)),
      events_(std::move(events)),
      // The layout passes ValidateLayout (this class's precondition): a 2 mm grid always fits
      // such a board.
      grid_(maze::CSpaceGrid::Create(layout).value()) {}

void MazeRun::Event(const std::string& line) const {
  if (events_ != nullptr) events_(line);
}

StatusOr<PrepareResult> MazeRun::Prepare() {
  PrepareResult r;
  // The tracking a created library gets, and an existing one must already have.
  const bool wants_tracking = options_.tracking_kp != 0 || options_.tracking_kd != 0;
  const records::PolicyTracking wanted =
      MazeTracking(options_.tracking_kp, options_.tracking_kd, options_.tracking_max_force);
  auto existing = client_.GetLibrary(options_.library);
  if (!existing.ok() && existing.status().IsNotFound()) {
    records::Library lib;
    lib.set_name(options_.library);
    lib.set_robot(records::ROBOT_MAZE);
    lib.set_kind("trajectory");
    lib.set_environment_id(layout_.name);
    lib.set_environment(maze::LayoutToJson(layout_));
    lib.set_description("trajlib-maze on " + layout_.name);
    if (wants_tracking) *lib.mutable_tracking() = wanted;
    auto created = client_.CreateLibrary(lib);
    // Another client may have created it in between; then it is used like any existing one.
    if (!created.ok() && created.status().code() != StatusCode::kAlreadyExists) {
      return created.status().WithContext("creating library '" + options_.library + "'");
    }
    r.created = created.ok();
    if (r.created) Event("created library '" + options_.library + "' for " + layout_.name);
    existing = client_.GetLibrary(options_.library);
  }
  if (!existing.ok()) return existing.status();
  const records::Library& info = existing->library();
  if (info.robot() != records::ROBOT_MAZE) {
    return Status::FailedPrecondition("library '" + options_.library + "' is not a maze library");
  }
  // A library planned for another board would steer the marble by walls that are not there.
  if (!info.environment_id().empty() && info.environment_id() != layout_.name) {
    return Status::FailedPrecondition("library '" + options_.library + "' was made for maze '" +
                                      info.environment_id() + "', not '" + layout_.name + "'");
  }
  // Nor would one planned on a board of the same name whose file was edited since: the server
  // grows on the stored board.
  if (!info.environment().empty()) {
    StatusOr<maze::Layout> stored =
        maze::ParseLayout(info.environment(), "library '" + options_.library + "'");
    if (!stored.ok()) return stored.status();
    if (!maze::SameBoard(*stored, layout_)) {
      return Status::FailedPrecondition(
          "library '" + options_.library + "' was planned on another board named '" + layout_.name +
          "' (its size, walls, holes, start or goal differ from --maze's): remove " +
          "it (trajlib rm " + options_.library + ") or name another --library");
    }
  }
  // --tracking sets the gains of a library the run creates; a stored library answers with its
  // own, so a run asking for other gains (none included) would measure something else than it
  // says.
  if (!r.created && options_.tracking_given) {
    const bool same = wants_tracking ? info.has_tracking() && info.tracking().SerializeAsString() ==
                                                                  wanted.SerializeAsString()
                                     : !info.has_tracking() || info.tracking().gains_size() == 0;
    if (!same) {
      return Status::FailedPrecondition(
          "library '" + options_.library + "' exists " + DescribeTracking(info) +
          "; --tracking only sets the gains of a library the run creates: remove it (trajlib rm " +
          options_.library + ") or name another --library");
    }
  }
  if (!r.created && info.has_tracking()) {
    Event("library '" + options_.library + "' answers " + DescribeTracking(info));
  }
  if (existing->pairs() == 0) {
    Event(Format("library '%s' is empty: planning the initial trajectory and %u more (seed %llu)",
                 options_.library.c_str(), options_.extra,
                 static_cast<unsigned long long>(options_.seed)));
    if (options_.progress != nullptr) {
      options_.progress->Tick("initial growth of '" + options_.library + "': the server plans " +
                              Plural(1 + options_.extra, "trajectory", "trajectories"));
    }
    auto grown = client_.Grow(options_.library, GrowMode::kInitial, {}, options_.extra,
                              options_.seed, options_.plan_time_s, options_.model_update);
    if (options_.progress != nullptr) options_.progress->EndTick();
    if (!grown.ok()) return grown.status().WithContext("initial growth");
    r.initial_growth = true;
    r.grow = *grown;
    Event("initial growth: " + DescribeGrowth(*grown));
    existing = client_.GetLibrary(options_.library);
    if (!existing.ok()) return existing.status();
    if (existing->pairs() == 0) {
      return Status::FailedPrecondition("library '" + options_.library +
                                        "' is still empty after the initial growth");
    }
  }
  r.summary = *existing;
  return r;
}

double MazeRun::Progress(const Eigen::Vector2d& position) {
  const double d = grid_.InterpolatedDistanceToGoal(position);
  if (std::isfinite(d)) last_progress_ = d;
  return last_progress_;
}

Status MazeRun::GrowFrom(const std::vector<double>& states, uint32_t extra, const char* why,
                         StartResult* result) {
  if (!options_.growth || states.empty()) return Status::Ok();
  if (options_.progress != nullptr) {
    options_.progress->Tick("start " + std::to_string(result->index) + ": growth after " + why +
                            ", the server plans");
  }
  auto grown = client_.Grow(options_.library, GrowMode::kFrom, states, extra, 0,
                            options_.plan_time_s, options_.model_update);
  if (options_.progress != nullptr) options_.progress->EndTick();
  if (!grown.ok()) {
    // Planning outlasted the client's deadline; the server still finishes and adds the plan,
    // so the trial goes on and the next queries may already use it.
    if (grown.status().code() == StatusCode::kDeadlineExceeded) {
      ++result->growth_timeouts;
      Event(Format("start %d: growth after %s got no answer in time: %s", result->index, why,
                   grown.status().ToString().c_str()));
      return Status::Ok();
    }
    return grown.status().WithContext(std::string("growth after ") + why);
  }
  result->added += grown->added;
  result->model_steps += grown->model_steps;
  result->plan_seconds.push_back(grown->planning_s / std::max<uint32_t>(grown->tried, 1));
  if (options_.model_update) {
    Event(Format("start %d: growth planned on %s (%s from them)", result->index,
                 Plural(grown->model_observations, "observed transition").c_str(),
                 Plural(grown->model_steps, "model step").c_str()));
  }
  Event(Format("start %d: growth after %s from %s: %s", result->index, why,
               Plural(states.size() / 4, "state").c_str(), DescribeGrowth(*grown).c_str()));
  return Status::Ok();
}

Status MazeRun::SendFeedback(const std::vector<uint64_t>& segments, Outcome outcome,
                             const char* why, StartResult* result) {
  const std::vector<uint64_t> none;
  const std::vector<uint64_t>& used = options_.feedback ? segments : none;
  std::span<const double> pending;
  if (options_.model_update)
    pending = std::span<const double>(observations_).subspan(observations_sent_);
  if (used.empty() && pending.empty()) return Status::Ok();
  // Whole transitions per request; the segments go with the first.
  constexpr size_t kChunk = client::kMaxFeedbackObservationNumbers -
                            client::kMaxFeedbackObservationNumbers % maze::kObservationWidth;
  bool first = true;
  while (first || !pending.empty()) {
    const size_t n = std::min(pending.size(), kChunk);
    auto sent = client_.Feedback(
        options_.library, first ? std::span<const uint64_t>(used) : std::span<const uint64_t>(),
        outcome, pending.first(n));
    if (!sent.ok()) return sent.status().WithContext(std::string("feedback on ") + why);
    result->discounted += sent->updated;
    result->observed += sent->observed;
    observations_sent_ += n;
    pending = pending.subspan(n);
    if (first && outcome != Outcome::kSuccess && !used.empty()) {
      Event(Format("start %d: %s at step %d: %u of %s discounted", result->index, why,
                   result->steps, sent->updated, Plural(used.size(), "segment").c_str()));
    }
    if (n > 0) {
      Event(Format("start %d: %s stored (%llu in the library)", result->index,
                   Plural(sent->observed, "observed transition").c_str(),
                   static_cast<unsigned long long>(sent->observations)));
    }
    first = false;
  }
  return Status::Ok();
}

StatusOr<StartResult> MazeRun::RunStart(int index, maze::MazeDriver& driver) {
  StartResult result;
  result.index = index;
  if (options_.trace) {
    result.trace.maze = layout_.name;
    result.trace.library = options_.library;
    result.trace.index = index;
    result.trace.period_s = driver.period();
    result.trace.steps.reserve(options_.max_steps);
  }
  maze::MazeState start;
  start.position = layout_.start;
  maze::MazeState state = driver.Reset(start);
  observations_.clear();
  observations_sent_ = 0;
  if (options_.model_update) {
    observations_.reserve(maze::kObservationWidth * static_cast<size_t>(options_.max_steps));
  }
  last_progress_ = grid_.InterpolatedDistanceToGoal(layout_.start);

  // Per query k: the state it was made in (4 numbers), the segment that answered and the
  // progress measure there. Kept for the whole trial: at most max_steps entries.
  std::vector<double> states;
  std::vector<uint64_t> segments;
  std::vector<double> progress;
  states.reserve(4 * static_cast<size_t>(options_.max_steps));
  segments.reserve(options_.max_steps);
  progress.reserve(options_.max_steps + 1);
  size_t window_start = 0;  // first query of the current stall window

  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(driver.period()));
  auto next_tick = std::chrono::steady_clock::now();
  maze::StepResult step;
  client::PolicyResult reply;  // reused by every query of the trial: the control loop allocates
  for (;;) {                   // nothing per period for it
    const double s[4] = {state.position.x(), state.position.y(), state.velocity.x(),
                         state.velocity.y()};
    progress.push_back(Progress(state.position));
    const size_t k = segments.size();
    if (result.steps >= options_.max_steps) {
      // Before the stall check: a trial that ends here is a timeout, reported (and grown
      // from) once.
      result.end = TrialEnd::kTimeout;
      break;
    }
    // Stall (3.3.1): the marble has stopped making progress through the maze, e.g. pushed into
    // a corner; a path from where it is covers that state.
    if (options_.stall_steps > 0 && k - window_start >= static_cast<size_t>(options_.stall_steps) &&
        progress[k - options_.stall_steps] - progress[k] < options_.stall_progress) {
      ++result.stalls;
      if (options_.trace) result.trace.stalls.push_back(static_cast<int>(k));
      // The segments that led up to the stall: those of the window without progress.
      const size_t from = std::max(window_start, k - static_cast<size_t>(options_.stall_steps));
      const std::vector<uint64_t> used(segments.begin() + from, segments.end());
      TRAJLIB_RETURN_IF_ERROR(SendFeedback(Distinct(used), Outcome::kStall, "stall", &result));
      TRAJLIB_RETURN_IF_ERROR(GrowFrom(std::vector<double>(s, s + 4), 0, "stall", &result));
      window_start = k;
    }

    if (const Status queried = client_.Query(options_.library, s, &reply); !queried.ok()) {
      return queried.WithContext(Format("policy query at step %d", result.steps));
    }
    if (reply.action.size() != 2 || !std::isfinite(reply.action[0]) ||
        !std::isfinite(reply.action[1])) {
      return Status::Internal(
          Format("the policy answered %zu numbers at step %d, not a finite (fx, fy)",
                 reply.action.size(), result.steps));
    }
    states.insert(states.end(), s, s + 4);
    segments.push_back(reply.segment);
    if (options_.trace) {
      result.trace.steps.push_back({{s[0], s[1], s[2], s[3]},
                                    {reply.action[0], reply.action[1]},
                                    reply.segment,
                                    reply.distance});
    }

    if (options_.realtime) {
      // After a pause (growth) the next period starts now: a real marble does not wait either,
      // and catching up in a burst of steps would not be 30 Hz.
      next_tick = std::max(next_tick + period, std::chrono::steady_clock::now());
      std::this_thread::sleep_until(next_tick);
    }
    step = driver.Step(Eigen::Vector2d(reply.action[0], reply.action[1]));
    ++result.steps;
    state = step.state;
    if (options_.model_update && step.event == maze::MazeEvent::kNone) {
      observations_.insert(observations_.end(), s, s + 4);
      observations_.push_back(reply.action[0]);
      observations_.push_back(reply.action[1]);
      for (double v :
           {state.position.x(), state.position.y(), state.velocity.x(), state.velocity.y()}) {
        observations_.push_back(v);
      }
    }
    if (step.event == maze::MazeEvent::kGoal) {
      result.end = TrialEnd::kGoal;
      break;
    }
    if (step.event == maze::MazeEvent::kHole) {
      result.end = TrialEnd::kHole;
      result.hole = step.hole;
      break;
    }
  }
  result.success = result.end == TrialEnd::kGoal;
  result.trace.end = std::string(TrialEndName(result.end));
  result.trace.hole = result.hole;
  result.final_distance = Progress(state.position);

  if (result.success) {
    // Nothing to discount; the server learns which segments made it.
    TRAJLIB_RETURN_IF_ERROR(
        SendFeedback(Distinct(segments), Outcome::kSuccess, "success", &result));
  } else {
    const size_t n = segments.size();
    const size_t from =
        n > static_cast<size_t>(options_.failure_steps) ? n - options_.failure_steps : 0;
    const size_t discount_from =
        n > static_cast<size_t>(options_.discount_steps) ? n - options_.discount_steps : 0;
    const std::vector<uint64_t> used(segments.begin() + discount_from, segments.end());
    TRAJLIB_RETURN_IF_ERROR(
        SendFeedback(Distinct(used), Outcome::kFailure, TrialEndName(result.end), &result));
    // The last states before the failure, latest first: where no plan exists (the fall was
    // already certain) the server backs up to earlier ones.
    std::vector<double> backup;
    for (size_t i = n; i > from; i -= std::min<size_t>(options_.backup_stride, i - from)) {
      backup.insert(backup.end(), states.begin() + 4 * (i - 1), states.begin() + 4 * i);
    }
    TRAJLIB_RETURN_IF_ERROR(
        GrowFrom(backup, options_.failure_extra, TrialEndName(result.end), &result));
  }

  auto info = client_.GetLibrary(options_.library);
  if (!info.ok()) return info.status();
  result.library_trajectories = info->trajectories();
  result.library_pairs = info->pairs();
  return result;
}

}  // namespace trajlib::maze_client
