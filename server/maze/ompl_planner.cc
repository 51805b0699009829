// OMPL's control-based planners on the marble maze model. The only file that includes OMPL.
#include "server/maze/ompl_planner.h"

#include <ompl/base/goals/GoalRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <cmath>
#include <mutex>

namespace ob = ompl::base;
namespace oc = ompl::control;

namespace trajlib::maze {
namespace {

MazeState FromOmpl(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  MazeState m;
  m.position = Eigen::Vector2d(v->values[0], v->values[1]);
  m.velocity = Eigen::Vector2d(v->values[2], v->values[3]);
  return m;
}

void ToOmpl(const MazeState& m, ob::State* s) {
  auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  v->values[0] = m.position.x();
  v->values[1] = m.position.y();
  v->values[2] = m.velocity.x();
  v->values[3] = m.velocity.y();
}

class GoalZone : public ob::GoalRegion {
 public:
  GoalZone(const ob::SpaceInformationPtr& si, const Layout& layout)
      : ob::GoalRegion(si), center_(layout.goal_center), radius_(layout.goal_radius) {
    setThreshold(1e-9);
  }
  double distanceGoal(const ob::State* s) const override {
    return std::max(0.0, (FromOmpl(s).position - center_).norm() - radius_);
  }

 private:
  Eigen::Vector2d center_;
  double radius_;
};

std::shared_ptr<oc::SimpleSetup> MakeSetup(const MazeModel* model, const CSpaceGrid* grid,
                                           const OmplPlannerOptions& o) {
  const Layout& l = model->layout();
  auto space = std::make_shared<ob::RealVectorStateSpace>(4);
  ob::RealVectorBounds sb(4);
  sb.setLow(0, 0);
  sb.setHigh(0, l.width);
  sb.setLow(1, 0);
  sb.setHigh(1, l.height);
  for (int i = 2; i < 4; ++i) {
    sb.setLow(i, -o.max_speed);
    sb.setHigh(i, o.max_speed);
  }
  space->setBounds(sb);
  auto controls = std::make_shared<oc::RealVectorControlSpace>(space, 2);
  ob::RealVectorBounds cb(2);
  cb.setLow(-o.max_force);
  cb.setHigh(o.max_force);
  controls->setBounds(cb);
  auto ss = std::make_shared<oc::SimpleSetup>(controls);
  ss->setStateValidityChecker([space, grid, l](const ob::State* s) {
    const MazeState m = FromOmpl(s);
    if (!m.position.allFinite() || !space->satisfiesBounds(s)) return false;
    // A goal-zone state counts as valid even where the zone overlaps blocked cells.
    if ((m.position - l.goal_center).norm() <= l.goal_radius) return true;
    return grid->FreeAt(m.position);
  });
  ss->setStatePropagator(
      [model](const ob::State* from, const oc::Control* c, double duration, ob::State* to) {
        const double* u = c->as<oc::RealVectorControlSpace::ControlType>()->values;
        MazeState s = FromOmpl(from);
        const int periods = std::max(1, static_cast<int>(std::lround(duration / model->period())));
        for (int i = 0; i < periods; ++i) {
          const StepResult r = model->Step(s, Eigen::Vector2d(u[0], u[1]));
          s = r.state;
          if (r.event == MazeEvent::kHole) {
            s.position = Eigen::Vector2d(NAN, NAN);  // invalid: the validity checker refuses it
            break;
          }
          if (r.event == MazeEvent::kGoal) break;
        }
        ToOmpl(s, to);
      });
  const oc::SpaceInformationPtr& si = ss->getSpaceInformation();
  si->setPropagationStepSize(model->period());
  si->setMinMaxControlDuration(1, o.max_periods);
  si->setStateValidityCheckingResolution(0.01);
  return ss;
}

ob::PlannerPtr MakePlanner(const std::string& name, const oc::SpaceInformationPtr& si) {
  if (name == "sst") return std::make_shared<oc::SST>(si);
  if (name == "rrt") return std::make_shared<oc::RRT>(si);
  return nullptr;
}

std::once_flag quiet_once;

}  // namespace

StatusOr<std::unique_ptr<OmplPlanner>> OmplPlanner::Create(const MazeModel* model,
                                                           const CSpaceGrid* grid,
                                                           const OmplPlannerOptions& options) {
  std::call_once(quiet_once, [] { ompl::msg::setLogLevel(ompl::msg::LOG_WARN); });
  // Check the name and every parameter once, on a throw-away problem.
  auto ss = MakeSetup(model, grid, options);
  ob::PlannerPtr planner = MakePlanner(options.planner, ss->getSpaceInformation());
  if (planner == nullptr) {
    return Status::InvalidArgument("unknown OMPL planner '" + options.planner +
                                   "' (choose sst or rrt)");
  }
  for (const auto& [key, value] : options.params) {
    if (!planner->params().hasParam(key)) {
      return Status::InvalidArgument("planner " + options.planner + " has no parameter '" + key +
                                     "'");
    }
    if (!planner->params().setParam(key, value)) {
      return Status::InvalidArgument("planner " + options.planner + ": bad value '" + value +
                                     "' for " + key);
    }
  }
  return std::unique_ptr<OmplPlanner>(new OmplPlanner(model, grid, options));
}

PlanResult OmplPlanner::Plan(const MazeState& from, const PlannerLimits& limits) const {
  const auto started = std::chrono::steady_clock::now();
  PlanResult result;
  auto ss = MakeSetup(model_, grid_, options_);
  const oc::SpaceInformationPtr& si = ss->getSpaceInformation();
  ob::ScopedState<ob::RealVectorStateSpace> start(ss->getStateSpace());
  ToOmpl(from, start.get());
  if (!from.position.allFinite() || !from.velocity.allFinite() || !si->isValid(start.get())) {
    result.status = PlannerStatus::kInvalidStart;
    result.message = "the start is not a free state of the maze";
    return result;
  }
  ss->setStartState(start);
  ss->setGoal(std::make_shared<GoalZone>(si, model_->layout()));
  ob::PlannerPtr planner = MakePlanner(options_.planner, si);
  for (const auto& [key, value] : options_.params) planner->params().setParam(key, value);
  ss->setPlanner(planner);
  // OMPL's seed is process-wide and takes effect only before its first random number: the
  // first planner's seed seeds the process, and later plans continue that stream (OMPL prints
  // an error for every later setSeed).
  static std::once_flag seeded;
  std::call_once(seeded, [this] { ompl::RNG::setSeed(options_.seed); });
  ss->setup();
  // RRT stops at its first exact plan; SST records its solution only when its time is up.
  const ob::PlannerStatus status = ss->solve(limits.time.count());
  ob::PlannerData data(si);
  ss->getPlannerData(data);
  result.expansions = data.numVertices();
  if (status == ob::PlannerStatus::EXACT_SOLUTION) {
    oc::PathControl& path = ss->getSolutionPath();
    MazeState s = from;
    for (size_t i = 0; i < path.getControlCount(); ++i) {
      const double* u = path.getControl(i)->as<oc::RealVectorControlSpace::ControlType>()->values;
      const int periods =
          std::max(1, static_cast<int>(std::lround(path.getControlDuration(i) / model_->period())));
      bool reached = false;
      for (int k = 0; k < periods && !reached; ++k) {
        result.steps.push_back({s, Eigen::Vector2d(u[0], u[1])});
        const StepResult r = model_->Step(s, Eigen::Vector2d(u[0], u[1]));
        s = r.state;
        reached = r.event == MazeEvent::kGoal;
      }
      if (reached) break;
    }
    result.final_state = s;
    result.status = PlannerStatus::kExactSolution;
  } else if (status == ob::PlannerStatus::TIMEOUT ||
             status == ob::PlannerStatus::APPROXIMATE_SOLUTION) {
    result.status = PlannerStatus::kTimeout;
    result.message = std::string("OMPL: ") + status.asString();
  } else {
    result.status = PlannerStatus::kInfeasible;
    result.message = std::string("OMPL: ") + status.asString();
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return result;
}

}  // namespace trajlib::maze
