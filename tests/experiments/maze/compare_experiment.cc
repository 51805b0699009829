// The central comparison of the thesis on the ch. 2 mazes.
#include "tests/experiments/maze/compare_experiment.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <utility>

#include "records.pb.h"
#include "server/core/metric.h"
#include "server/core/policy_library.h"
#include "server/maze/dp/policy_classifier.h"
#include "server/maze/dp/transfer.h"
#include "server/maze/dp/trial.h"
#include "server/maze/dp/value_iteration.h"
#include "server/maze/library_growth.h"
#include "tests/experiments/maze/maze_pools.h"

namespace trajlib::maze::dp {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

std::string Fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return std::string(buf);
}

std::string Rate(const Robustness& r) {
  std::string s(std::to_string(r.successes));
  s.append("/");
  s.append(std::to_string(r.trials));
  return s;
}

TrialOptions NoisyTrial(const CompareOptions& o, int k) {
  TrialOptions t = o.protocol.trial;
  t.noise = o.noise;
  t.seed = static_cast<uint64_t>(k);
  return t;
}

/// `policy` over the robustness trials: noise seeds 1..o.trials.
StatusOr<Robustness> RunNoisy(const MazeMdp& mdp, const TrialPolicy& policy,
                              const CompareOptions& o) {
  Robustness r;
  for (int k = 1; k <= o.trials; ++k) {
    TRAJLIB_ASSIGN_OR_RETURN(const TrialResult t, RunTrial(mdp, policy, NoisyTrial(o, k)));
    ++r.trials;
    if (t.solved) ++r.successes;
    if (t.end == MazeEvent::kHole) ++r.holes;
    if (t.end == MazeEvent::kNone) ++r.timeouts;
  }
  return r;
}

/// A sweep and the protocol trial of a DP method, both timed into `run`.
template <typename Sweeper>
Status SolveTimed(const MazeMdp& mdp, Sweeper* dp, const SolveProtocol& protocol, DpRun* run) {
  TRAJLIB_ASSIGN_OR_RETURN(const SolveResult r,
                           SolveByProtocol(
                               [&] {
                                 const auto t0 = Clock::now();
                                 const uint64_t b = dp->Sweep();
                                 run->sweep_seconds += Seconds(t0, Clock::now());
                                 return b;
                               },
                               [&] {
                                 const auto t0 = Clock::now();
                                 StatusOr<TrialResult> t = RunTrial(
                                     mdp, GreedyPolicy(mdp, dp->value().values), protocol.trial);
                                 run->trial_seconds += Seconds(t0, Clock::now());
                                 return t;
                               },
                               protocol));
  run->solved = r.solved;
  run->sweeps = r.sweeps;
  run->backups = r.backups;
  run->trial_steps = r.trial.steps;
  return Status::Ok();
}

std::string DpLine(const DpRun& r) {
  std::string s(r.solved ? "solved" : "UNSOLVED");
  s.append(" after ");
  s.append(std::to_string(r.sweeps));
  s.append(" sweeps, ");
  s.append(std::to_string(r.backups));
  s.append(" backups, ");
  s.append(Fixed(r.seconds(), 2));
  s.append(" s; noisy ");
  s.append(Rate(r.noisy));
  return s;
}

/// The nearest-neighbour policy of `library` as DP action indices; records the states it is
/// asked about in `visited` when that is set. The library's Status when it refuses a query (an
/// empty library or a non-finite state: neither happens in a trial).
TrialPolicy LibraryPolicy(const core::PolicyLibrary& library, const MazeMdp& mdp,
                          std::vector<MazeState>* visited) {
  return [&library, &mdp, visited](const MazeState& s) -> StatusOr<int> {
    if (visited != nullptr) visited->push_back(s);
    const double q[4] = {s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y()};
    core::PolicyAnswer answer;
    const Status st = library.Query(std::span<const double>(q, 4), &answer);
    if (!st.ok()) return st.WithContext("library query");
    return NearestAction(mdp.actions(), Eigen::Vector2d(answer.action[0], answer.action[1]));
  };
}

/// A library file of `trajectories` as the server holds it: robot maze, kind "trajectory",
/// the maze's default metric, ids 1, 2, ...
records::LibraryFile LibraryOf(const Layout& layout,
                               const std::vector<records::Trajectory>& trajectories) {
  records::LibraryFile file;
  records::Library* lib = file.mutable_library();
  lib->set_name("compare");
  lib->set_robot(records::ROBOT_MAZE);
  lib->set_kind("trajectory");
  lib->set_environment_id(layout.name);
  lib->set_state_dim(core::StateDim(records::ROBOT_MAZE));
  lib->set_action_dim(core::ActionDim(records::ROBOT_MAZE));
  lib->set_version(trajectories.size());
  *lib->mutable_metric() = core::DefaultMetric(records::ROBOT_MAZE);
  for (const records::Trajectory& t : trajectories) {
    records::Trajectory* added = file.add_trajectories();
    *added = t;
    added->set_id(static_cast<uint64_t>(file.trajectories_size()));
  }
  return file;
}

/// The last states of a failed trial to grow from, latest first (see CompareOptions).
std::vector<double> BackupStates(const std::vector<MazeState>& visited, const CompareOptions& o) {
  const size_t n = visited.size();
  const size_t steps = static_cast<size_t>(std::max(o.failure_steps, 1));
  const size_t stride = static_cast<size_t>(std::max(o.backup_stride, 1));
  const size_t from = n > steps ? n - steps : 0;
  std::vector<double> out;
  for (size_t i = n; i > from; i -= std::min(stride, i - from)) {
    const MazeState& s = visited[i - 1];
    out.insert(out.end(), {s.position.x(), s.position.y(), s.velocity.x(), s.velocity.y()});
  }
  return out;
}

/// The trajectory library on one maze (see RunCompareExperiment).
StatusOr<LibraryRun> RunLibrary(const MazeMdp& mdp, const CompareOptions& o,
                                double* grower_seconds) {
  const Layout& layout = mdp.layout();
  const auto g0 = Clock::now();
  TRAJLIB_ASSIGN_OR_RETURN(
      std::unique_ptr<MazeGrower> grower,
      MazeGrower::Create(LayoutToJson(layout), o.astar, mdp.simulator().params()));
  *grower_seconds = Seconds(g0, Clock::now());

  LibraryRun run;
  std::vector<records::Trajectory> plans;
  const std::vector<double> start = {layout.start.x(), layout.start.y(), 0.0, 0.0};
  TRAJLIB_ASSIGN_OR_RETURN(GrowthReport first, grower->From(start, o.limits));
  run.plans += static_cast<int>(first.tried);
  run.planning_seconds += first.planning_s;
  run.first_plan_seconds = first.planning_s;
  run.first_status = PlannerStatusName(first.last_status);
  if (first.trajectories.empty()) return run;
  run.planned = true;
  run.first_plan_steps = first.trajectories[0].states_size() / 4;
  plans.push_back(first.trajectories[0]);

  std::unique_ptr<core::PolicyLibrary> library;
  auto rebuild = [&]() -> Status {
    const auto t0 = Clock::now();
    TRAJLIB_ASSIGN_OR_RETURN(library, core::PolicyLibrary::Build(LibraryOf(layout, plans)));
    run.build_seconds += Seconds(t0, Clock::now());
    return Status::Ok();
  };
  TRAJLIB_RETURN_IF_ERROR(rebuild());
  // The library of the first plan alone: the single-trajectory baseline (not timed).
  TRAJLIB_ASSIGN_OR_RETURN(run.single, RunNoisy(mdp, LibraryPolicy(*library, mdp, nullptr), o));

  // One library trial (noise seed 1000 + k, apart from the robustness trials' 1..trials),
  // growing from where it failed. Returns whether it succeeded.
  std::vector<MazeState> visited;
  int trials = 0;
  auto trial_and_grow = [&]() -> StatusOr<bool> {
    ++trials;
    visited.clear();
    const auto t0 = Clock::now();
    TRAJLIB_ASSIGN_OR_RETURN(
        const TrialResult t,
        RunTrial(mdp, LibraryPolicy(*library, mdp, &visited), NoisyTrial(o, 1000 + trials)));
    run.trial_seconds += Seconds(t0, Clock::now());
    if (t.solved) return true;
    if (static_cast<int>(plans.size()) >= o.max_growth) return false;
    TRAJLIB_ASSIGN_OR_RETURN(GrowthReport grown, grower->From(BackupStates(visited, o), o.limits));
    run.plans += static_cast<int>(grown.tried);
    run.planning_seconds += grown.planning_s;
    if (grown.trajectories.empty()) return false;  // the next trial's noise fails elsewhere
    plans.push_back(grown.trajectories[0]);
    TRAJLIB_RETURN_IF_ERROR(rebuild());
    return false;
  };
  while (trials < o.max_library_trials) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool solved, trial_and_grow());
    if (solved) {
      run.solved = true;
      break;
    }
    if (static_cast<int>(plans.size()) >= o.max_growth) break;
  }
  run.trials = trials;
  run.first_seconds = run.planning_seconds + run.build_seconds;
  run.trajectories = static_cast<int>(plans.size());
  run.pairs = library->pairs();
  TRAJLIB_ASSIGN_OR_RETURN(run.noisy, RunNoisy(mdp, LibraryPolicy(*library, mdp, nullptr), o));

  // Learning on: the library as a robot would have it after `learning_trials` trials.
  while (run.solved && trials < o.learning_trials) {
    TRAJLIB_ASSIGN_OR_RETURN(const bool solved, trial_and_grow());
    (void)solved;
  }
  run.learned_trials = trials;
  run.learned_trajectories = static_cast<int>(plans.size());
  run.learned_pairs = library->pairs();
  run.learned_seconds = run.planning_seconds + run.build_seconds;
  if (run.learned_trials > run.trials) {
    TRAJLIB_ASSIGN_OR_RETURN(run.learned, RunNoisy(mdp, LibraryPolicy(*library, mdp, nullptr), o));
  } else {
    run.learned = run.noisy;
  }
  return run;
}

}  // namespace

AStarParams CompareAStarParams(const DpParams& dp) {
  AStarParams p;
  p.max_force = dp.max_force;
  p.force_resolution = dp.max_force;
  p.velocity_bin = 0.004;
  return p;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

StatusOr<CompareResult> RunCompareExperiment(const CompareOptions& o) {
  if (o.train < 1 || o.train > o.train_pool || o.test < 1 || o.trials < 1 || o.max_growth < 1 ||
      !(o.noise >= 0)) {
    return Status::InvalidArgument(
        "compare experiment: train, test, trials or max_growth out of range, or negative noise");
  }
  TRAJLIB_ASSIGN_OR_RETURN(
      MazePools pools, MakeMazePools(o.seed, o.train_pool, std::max(o.test_pool, o.test), o.maze));
  CompareResult result;

  // Training mazes, solved and described as exp-dp-transfer's first sequence does.
  const auto train0 = Clock::now();
  TRAJLIB_ASSIGN_OR_RETURN(PolicyClassifier classifier,
                           PolicyClassifier::Create(FeatureDimension(o.features.description)));
  for (int j = 0; j < o.train; ++j) {
    const Layout& l = pools.train[static_cast<size_t>(j)];
    TRAJLIB_ASSIGN_OR_RETURN(const MazeMdp mdp, MazeMdp::Create(l, o.dp));
    ValueIteration vi(mdp);
    TRAJLIB_ASSIGN_OR_RETURN(
        const SolveResult r,
        SolveByProtocol(
            [&] { return vi.Sweep(); },
            [&] { return RunTrial(mdp, GreedyPolicy(mdp, vi.value().values), o.protocol.trial); },
            o.protocol));
    while (vi.sweeps() < o.train_sweeps) vi.Sweep();
    const LocalFeatures features(l, o.features);
    TRAJLIB_ASSIGN_OR_RETURN(const LocalPairs pairs,
                             DescribeSolvedMaze(mdp, features, vi.policy(), vi.value()));
    TRAJLIB_RETURN_IF_ERROR(AddPairs(pairs, &classifier));
    o.Report("train maze " + std::to_string(j) + ": " + (r.solved ? "solved" : "UNSOLVED") +
             " after " + std::to_string(r.sweeps) + " sweeps; " + std::to_string(pairs.size()) +
             " pairs");
  }
  classifier.Build();
  result.classifier_pairs = classifier.size();
  result.train_seconds = Seconds(train0, Clock::now());

  for (int t = 0; t < o.test; ++t) {
    const Layout& l = pools.test[static_cast<size_t>(t)];
    CompareMazeResult m;
    m.maze = t;
    m.name = l.name;
    const auto m0 = Clock::now();
    TRAJLIB_ASSIGN_OR_RETURN(const MazeMdp mdp, MazeMdp::Create(l, o.dp));
    m.mdp_seconds = Seconds(m0, Clock::now());
    result.states = mdp.num_states();
    result.actions = mdp.num_actions();

    // Value iteration from scratch.
    {
      ValueIteration vi(mdp);
      TRAJLIB_RETURN_IF_ERROR(SolveTimed(mdp, &vi, o.protocol, &m.value_iteration));
      TRAJLIB_ASSIGN_OR_RETURN(m.value_iteration.noisy,
                               RunNoisy(mdp, GreedyPolicy(mdp, vi.value().values), o));
    }
    o.Report("test maze " + std::to_string(t) + ": value iteration " + DpLine(m.value_iteration));

    // Transfer-initialised policy iteration: the test maze's description and initial policy
    // count towards its time, the classifier (training) does not.
    {
      const auto i0 = Clock::now();
      const LocalFeatures features(l, o.features);
      const MazeDescription description = DescribeMaze(mdp, features);
      GpiOptions gpi = o.gpi;
      gpi.seed = o.gpi.seed ^ static_cast<uint64_t>(t + 1);
      TRAJLIB_ASSIGN_OR_RETURN(std::vector<uint8_t> initial,
                               InitialPolicy(mdp, description, classifier));
      TRAJLIB_ASSIGN_OR_RETURN(const std::unique_ptr<GeneralizedPolicyIteration> pi,
                               GeneralizedPolicyIteration::Create(mdp, std::move(initial), gpi));
      m.transfer.init_seconds = Seconds(i0, Clock::now());
      TRAJLIB_RETURN_IF_ERROR(SolveTimed(mdp, pi.get(), o.protocol, &m.transfer));
      TRAJLIB_ASSIGN_OR_RETURN(m.transfer.noisy,
                               RunNoisy(mdp, GreedyPolicy(mdp, pi->value().values), o));
    }
    o.Report("test maze " + std::to_string(t) + ": transfer " + DpLine(m.transfer));

    TRAJLIB_ASSIGN_OR_RETURN(m.library, RunLibrary(mdp, o, &m.grower_seconds));
    const LibraryRun& lr = m.library;
    std::string line("test maze ");
    line.append(std::to_string(t));
    line.append(": library ");
    if (!lr.planned) {
      line.append("NO PLAN from the start (");
      line.append(lr.first_status);
      line.append(")");
    } else {
      line.append(lr.solved ? "succeeded" : "FAILED");
      line.append(" at trial ");
      line.append(std::to_string(lr.trials));
      line.append(" with ");
      line.append(std::to_string(lr.trajectories));
      line.append(" trajectories (");
      line.append(std::to_string(lr.pairs));
      line.append(" pairs), ");
      line.append(Fixed(lr.seconds(), 2));
      line.append(" s; noisy ");
      line.append(Rate(lr.noisy));
      line.append(", first plan alone ");
      line.append(Rate(lr.single));
    }
    o.Report(line);
    result.mazes.push_back(std::move(m));
  }
  return result;
}

}  // namespace trajlib::maze::dp
