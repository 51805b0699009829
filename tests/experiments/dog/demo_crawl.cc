// The crawl script generator (see demo_crawl.h).
#include "tests/experiments/dog/demo_crawl.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "drivers/dog/sim/demo_player.h"
#include "drivers/dog/sim/step_geometry.h"

namespace trajlib::dog {
namespace {

// The highest terrain point within a foot radius of the segment a-b (x, y), sampled every 5 mm.
double HighestAlong(const Heightmap& terrain, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.005)));
  double top = -1e9;
  for (int k = 0; k <= n; ++k) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
    for (int d = 0; d < 9; ++d) {
      const double ang = 0.785398163 * d;
      const double r = d == 8 ? 0.0 : kFootRadius;
      const Eigen::Vector2d q = p + r * Eigen::Vector2d(std::cos(ang), std::sin(ang));
      if (terrain.Contains(q.x(), q.y())) top = std::max(top, terrain.Height(q.x(), q.y()));
    }
  }
  return top;
}

// The heading (rad) of an orientation: the angle of its x axis in the horizontal plane.
double Yaw(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

double Round(double v, double unit) { return std::round(v / unit) * unit; }

// The four commands of one step after `feet`, with the shift's margin and body height.
// `yaw` (rad) is the commanded trunk's heading after the shift, the frame of a body command.
std::vector<sim::DemoCommand> StepCommands(const Heightmap& terrain, const Vector12d& feet,
                                           const sim::Footstep& step, const CrawlScriptParams& p,
                                           double margin, double height, double nudge, bool orient,
                                           double yaw) {
  std::vector<sim::DemoCommand> out;
  const Leg leg = step.leg;
  {
    sim::DemoCommand shift;
    shift.kind = sim::DemoCommandKind::kShift;
    shift.support.fill(true);
    shift.support[leg] = false;
    shift.margin = margin;
    shift.shift_height = height;
    shift.orient = orient;
    shift.duration = p.shift_time;
    out.push_back(shift);
  }
  if (nudge > 0) {
    // The trunk a fraction of the foot's way towards its target, in the heading frame.
    const Eigen::Vector2d way =
        Eigen::Rotation2Dd(-yaw) * (step.target.head<2>() - feet.segment<2>(3 * leg)).eval();
    sim::DemoCommand body;
    body.kind = sim::DemoCommandKind::kBody;
    body.translation =
        Eigen::Vector3d(Round(nudge * way.x(), 1e-4), Round(nudge * way.y(), 1e-4), 0);
    body.duration = 0.5;
    out.push_back(body);
  }
  {
    const Eigen::Vector3d from = feet.segment<3>(3 * leg);
    const double carry =
        HighestAlong(terrain, from.head<2>(), step.target.head<2>()) + kFootRadius + p.clearance;
    sim::DemoCommand lift;
    lift.kind = sim::DemoCommandKind::kLift;
    lift.leg = leg;
    lift.lift_height = Round(std::max(p.min_lift, carry - from.z()), 1e-4);
    lift.duration = p.lift_time;
    out.push_back(lift);

    const double top = from.z() + lift.lift_height;
    const double rest = terrain.Height(step.target.x(), step.target.y()) + kFootRadius;
    sim::DemoCommand foot;
    foot.kind = sim::DemoCommandKind::kFoot;
    foot.leg = leg;
    foot.frame = sim::FootFrame::kTerrain;
    foot.point = Eigen::Vector3d(Round(step.target.x(), 1e-4), Round(step.target.y(), 1e-4),
                                 Round(std::max(0.0, top - rest), 1e-4));
    const double distance =
        (Eigen::Vector3d(step.target.x(), step.target.y(), rest + foot.point.z()) -
         Eigen::Vector3d(from.x(), from.y(), top))
            .norm();
    foot.duration = Round(std::max(p.min_carry_time, distance / p.carry_speed), 0.01);
    out.push_back(foot);

    sim::DemoCommand down;
    down.kind = sim::DemoCommandKind::kDown;
    down.leg = leg;
    down.point.z() = -sim::kDownPress;
    down.duration = p.down_time;
    out.push_back(down);
  }
  return out;
}

}  // namespace

sim::DemoScript CrawlScript(const Heightmap& terrain, const Eigen::Isometry3d& trunk,
                            const Vector12d& start_feet, const std::vector<sim::Footstep>& steps,
                            const CrawlScriptParams& p, int* refused) {
  sim::DemoScript script;
  Vector12d feet = start_feet;
  if (refused != nullptr) *refused = 0;
  struct Variant {
    double margin, height, nudge;
    bool orient;
  };
  std::vector<Variant> variants;
  for (bool orient : {true, false}) {
    for (double nudge : {0.0, 0.2, 0.35, 0.5}) {
      for (double drop : {0.0, 0.006, 0.013, 0.026, -0.01, -0.02}) {
        for (double margin : {p.margin, 0.02, 0.04, 0.05, 0.012}) {
          variants.push_back({margin, p.body_height - drop, nudge, orient});
        }
      }
    }
  }
  // The commanded trunk's heading before each step: a shift with `orient` turns it to the
  // feet's (sim::BodyOrientation, as the player does), one without keeps it.
  double yaw = Yaw(Eigen::Quaterniond(trunk.linear()));
  for (const sim::Footstep& step : steps) {
    std::vector<sim::DemoCommand> chosen;
    bool accepted = false;
    const double feet_yaw = Yaw(sim::BodyOrientation(feet));
    double chosen_yaw = feet_yaw;
    for (const Variant& v : variants) {
      const double shifted_yaw = v.orient ? feet_yaw : yaw;
      std::vector<sim::DemoCommand> cmds =
          StepCommands(terrain, feet, step, p, v.margin, v.height, v.nudge, v.orient, shifted_yaw);
      sim::DemoScript trial = script;
      trial.commands.insert(trial.commands.end(), cmds.begin(), cmds.end());
      if (chosen.empty()) chosen = cmds;
      if (sim::DemoPlayer::Create(trial, terrain, trunk, start_feet).ok()) {
        chosen = std::move(cmds);
        chosen_yaw = shifted_yaw;
        accepted = true;
        break;
      }
    }
    yaw = chosen_yaw;
    if (!accepted && refused != nullptr) ++*refused;
    script.commands.insert(script.commands.end(), chosen.begin(), chosen.end());
    feet.segment<3>(3 * step.leg) =
        Eigen::Vector3d(step.target.x(), step.target.y(),
                        terrain.Height(step.target.x(), step.target.y()) + kFootRadius);
  }
  sim::DemoCommand square;
  square.kind = sim::DemoCommandKind::kShift;
  square.support.fill(true);
  square.shift_height = p.body_height;
  square.orient = true;
  square.duration = p.shift_time;
  script.commands.push_back(square);
  sim::DemoCommand wait;
  wait.kind = sim::DemoCommandKind::kWait;
  wait.duration = 0.5;
  script.commands.push_back(wait);
  return script;
}

}  // namespace trajlib::dog
