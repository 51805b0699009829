// The gap-crossing script (see gap_crossing.h).
#include "tests/experiments/dog/gap_crossing.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "drivers/dog/terrain_generators.h"

namespace trajlib::dog {
namespace {

constexpr double kRunout = 0.3;
constexpr double kDeep = -0.1;

using sim::DemoCommand;
using sim::DemoCommandKind;

DemoCommand Body(double dz, double duration) {
  DemoCommand c;
  c.kind = DemoCommandKind::kBody;
  c.translation.z() = dz;
  c.duration = duration;
  return c;
}

DemoCommand Shift(Leg away, double margin, double duration) {
  DemoCommand c;
  c.kind = DemoCommandKind::kShift;
  c.support.fill(true);
  c.support[away] = false;
  c.margin = margin;
  c.duration = duration;
  return c;
}

DemoCommand Lift(Leg leg, double height, double duration) {
  DemoCommand c;
  c.kind = DemoCommandKind::kLift;
  c.leg = leg;
  c.lift_height = height;
  c.duration = duration;
  return c;
}

// To 0.1 mm, so that the written script reads as it was meant (0.58, not 0.5800000000000001).
double Round(double v) { return std::round(v * 1e4) / 1e4; }

DemoCommand Foot(Leg leg, double x, double y, double z, double duration) {
  DemoCommand c;
  c.kind = DemoCommandKind::kFoot;
  c.leg = leg;
  c.frame = sim::FootFrame::kTerrain;
  c.point = Eigen::Vector3d(Round(x), Round(y), Round(z));
  c.duration = duration;
  return c;
}

DemoCommand Down(Leg leg, double duration) {
  DemoCommand c;
  c.kind = DemoCommandKind::kDown;
  c.leg = leg;
  c.point.z() = -sim::kDownPress;
  c.duration = duration;
  return c;
}

}  // namespace

StatusOr<Trench> FindTrench(const Heightmap& terrain) {
  const double r = terrain.resolution();
  bool inside = false;
  Trench t;
  for (int ix = 0; ix < terrain.nx(); ++ix) {
    const double x = terrain.x0() + ix * r;
    const bool deep = terrain.Height(x, 0.0) < kDeep;
    if (deep && !inside) {
      t.near = x - 0.5 * r;
      inside = true;
    } else if (!deep && inside) {
      t.far = x - 0.5 * r;
      return t;
    }
  }
  return Status::NotFound("no trench along y = 0");
}

StatusOr<Heightmap> GapCourse(uint64_t course_seed) {
  TerrainOptions options;
  options.boards = 1;
  TRAJLIB_ASSIGN_OR_RETURN(const Heightmap course,
                           GenerateTerrain(TerrainKind::kGap, course_seed, options));
  return AppendRunout(course, kRunout);
}

StatusOr<sim::DemoScript> GapCrossingScript(uint64_t course_seed, const GapCrossingParams& p) {
  TRAJLIB_ASSIGN_OR_RETURN(const Heightmap course, GapCourse(course_seed));
  TRAJLIB_ASSIGN_OR_RETURN(const Trench trench, FindTrench(course));
  const double y = p.foot_y;
  const auto side = [y](Leg leg) { return IsLeft(leg) ? y : -y; };
  std::vector<DemoCommand> c;
  const auto step = [&](Leg leg, double x, double margin) {
    c.push_back(Shift(leg, margin, p.shift_time));
    c.push_back(Lift(leg, p.lift, p.lift_time));
    c.push_back(Foot(leg, x, side(leg), p.lift, p.carry_time));
    c.push_back(Down(leg, p.down_time));
  };
  const auto crawl = [&](const std::vector<std::pair<Leg, double>>& steps) {
    for (const auto& [leg, x] : steps) step(leg, x, p.margin);
  };

  // The crawl to the trench: the front feet in two steps to `front_before` before it, the hind
  // feet to 0.185 and 0.135 m behind them.
  const double front = trench.near - p.front_before;
  c.push_back(Body(-p.start_lower, 0.6));
  crawl({{kHR, front - 0.185},
         {kFR, front - 0.05},
         {kHL, front - 0.185},
         {kFL, front - 0.05},
         {kHR, front - 0.135},
         {kFR, front},
         {kHL, front - 0.135},
         {kFL, front}});

  // FL falls forward onto its foot: the foot reaches over the trench while the trunk lunges out
  // of the support triangle of FR, HL, HR; it stays out until FL is down.
  const double land = trench.far + p.front_beyond;
  c.push_back(Shift(kFL, p.margin, p.shift_time));
  c.push_back(Lift(kFL, 0.03, p.lift_time));
  DemoCommand lunge = Foot(kFL, land, y, 0.02, p.lunge_time);
  const double u =
      std::clamp((trench.width() - p.narrow_width) / (p.wide_width - p.narrow_width), 0.0, 1.0);
  lunge.translation = Eigen::Vector3d(
      Round(p.lunge_dx_narrow + u * (p.lunge_dx - p.lunge_dx_narrow)), 0, p.lunge_dz);
  lunge.dynamic = true;
  c.push_back(lunge);
  DemoCommand down = Down(kFL, p.lunge_down_time);
  down.dynamic = true;
  c.push_back(down);
  // FR steps across statically.
  c.push_back(Shift(kFR, p.margin, p.shift_time));
  c.push_back(Lift(kFR, 0.03, p.lift_time));
  c.push_back(Foot(kFR, land, -y, 0.02, p.carry_time));
  c.push_back(Down(kFR, 0.3));

  // The hind legs walk up to the trench and cross once the front feet are far enough on.
  const double hind = trench.near - p.front_before;
  const double f = trench.far;
  c.push_back(Body(-p.hind_lower, 0.5));
  crawl({{kHL, hind - 0.065},
         {kHR, hind - 0.065},
         {kFL, f + 0.1075},
         {kFR, f + 0.1075},
         {kHL, hind},
         {kHR, hind + p.hr_before_extra},
         {kFL, f + 0.1775},
         {kHL, f + p.hind_beyond}});
  step(kHR, f + p.hind_beyond + p.hr_beyond_extra, p.hr_margin);
  crawl({{kFR, f + 0.1775},
         {kFL, f + 0.2475},
         {kFR, f + 0.2475},
         {kHL, f + 0.1275},
         {kHR, f + 0.1275},
         // On flat ground.
         {kFL, f + 0.3175},
         {kFR, f + 0.3175},
         {kHL, f + 0.1975},
         {kHR, f + 0.1975}});
  DemoCommand four;
  four.kind = DemoCommandKind::kShift;
  four.support.fill(true);
  four.duration = p.shift_time;
  c.push_back(four);
  c.push_back(Body(p.hind_lower - p.lunge_dz + 0.01, 0.8));
  DemoCommand wait;
  wait.duration = 1.0;
  c.push_back(wait);

  sim::DemoScript s;
  s.name = "gap-1b-s" + std::to_string(course_seed) + "-cross";
  s.terrain = sim::DemoTerrain{"gap", 1, course_seed, kRunout, course.resolution()};
  s.start = sim::DemoStart{CourseStart().x(), CourseStart().y(), 0.0};
  s.commands = std::move(c);
  return s;
}

}  // namespace trajlib::dog
