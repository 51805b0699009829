// maze-rig-check: validates the hardware stand-in's physics against closed forms — a straight
// roll under a constant tilt against (5/7) g sin(theta), wall restitution, rest on a level board,
// the servo's slew — and prints the figures. Exit status 1 when the roll is off by more than 3%.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "drivers/maze/layout.h"
#include "drivers/maze/rig/maze_rig.h"

namespace {

using trajlib::maze::Layout;
using trajlib::maze::MazeState;
namespace rig = trajlib::maze::rig;

constexpr double kPi = 3.14159265358979323846;

// A 1 m board without walls or holes; the goal in a far corner.
Layout OpenBoard() {
  Layout l;
  l.name = "open";
  l.width = 1.0;
  l.height = 1.0;
  l.ball_radius = 0.00635;
  l.wall_radius = 0.0025;
  l.start = {0.5, 0.5};
  l.goal_center = {0.99, 0.99};
  l.goal_radius = 0.001;
  return l;
}

rig::RigOptions Exact() {
  rig::RigOptions o;
  o.conversion = rig::TiltConversion::kRollingBall;
  o.camera.noise = 0;
  o.camera.latency = 0;
  return o;
}

// Mean acceleration along `dir` between 0.3 s and 0.9 s under a constant force, from the true
// velocity; the servo has settled by 0.3 s.
double Roll(const rig::RigOptions& o, const Eigen::Vector2d& force, const Eigen::Vector2d& start,
            double* tilt_sin) {
  auto r = rig::MazeRig::Create(OpenBoard(), o);
  if (!r.ok()) {
    std::fprintf(stderr, "maze-rig-check: %s\n", r.status().ToString().c_str());
    std::exit(1);
  }
  rig::MazeRig& m = **r;
  MazeState s;
  s.position = start;
  m.Reset(s);
  const Eigen::Vector2d dir = force.normalized();
  double v0 = 0, t0 = 0;
  for (int k = 0; k < 27; ++k) {
    m.Step(force);
    if (k == 8) {
      v0 = m.true_state().velocity.dot(dir);
      t0 = m.time();
    }
  }
  const double v1 = m.true_state().velocity.dot(dir);
  *tilt_sin = rig::BoardGravity(m.tilt(), o.physics.gravity).norm() / o.physics.gravity;
  return (v1 - v0) / (m.time() - t0);
}

// Rolls into the right edge at speed v, stepping the rig at 1 ms; the normal speed just after
// the hit over just before, and the rolling speed once the board's friction has taken the spin
// (0.2 s later).
void Bounce(double v, double* immediate, double* settled) {
  rig::RigOptions o = Exact();
  o.camera.period = 1.0 / 30 / 32;  // one frame per physics step
  o.physics.steps_per_frame = 1;
  o.physics.rolling_resistance = 0;
  auto r = rig::MazeRig::Create(OpenBoard(), o);
  rig::MazeRig& m = **r;
  MazeState s;
  s.position = {1.0 - 0.00635 - 0.002, 0.5};
  s.velocity = {v, 0};
  m.Reset(s);
  double before = v, after = 0, prev = v;
  int k = 0;
  for (; k < 100; ++k) {
    if (m.Step({0, 0}).wall_hits > 0) break;
    prev = m.true_state().velocity.x();
  }
  before = prev;
  // The contact lasts a few ms; the fastest rebound is its end (the spin then slows it).
  for (int j = 0; j < 20; ++j) {
    m.Step({0, 0});
    after = std::max(after, -m.true_state().velocity.x());
  }
  *immediate = after / before;
  for (int j = 0; j < 200; ++j) m.Step({0, 0});
  *settled = -m.true_state().velocity.x() / before;
}

}  // namespace

int main() {
  bool ok = true;
  std::printf("maze-rig-check: the stand-in's physics against closed forms\n\n");
  std::printf("straight roll under a constant tilt (0.3-0.9 s, true velocity, no camera):\n");
  std::printf("  %-28s %8s %10s %10s %10s %7s\n", "case", "tilt deg", "a m/s^2", "5/7gsin",
              "expected", "ratio");
  const struct {
    const char* name;
    Eigen::Vector2d force;
    bool resistance;
  } cases[] = {
      {"+x 3.5 mN, no resistance", {0.0035, 0}, false},
      {"-y 7 mN, no resistance", {0, -0.007}, false},
      {"diag 7 mN, no resistance", {0.007, 0.007}, false},
      {"+x 3.5 mN, resistance 0.02", {0.0035, 0}, true},
  };
  for (const auto& c : cases) {
    rig::RigOptions o = Exact();
    if (!c.resistance) o.physics.rolling_resistance = 0;
    double sin_t = 0;
    const Eigen::Vector2d start = Eigen::Vector2d(0.5, 0.5) - 0.2 * c.force.normalized();
    const double a = Roll(o, c.force, start, &sin_t);
    const double g = o.physics.gravity;
    const double ideal = 5.0 / 7.0 * g * sin_t;
    const double cos_t = std::sqrt(1 - sin_t * sin_t);
    const double expected = 5.0 / 7.0 * g * (sin_t - o.physics.rolling_resistance * cos_t);
    const double ratio = a / expected;
    if (!c.resistance && std::abs(ratio - 1) > 0.03) ok = false;
    std::printf("  %-28s %8.3f %10.4f %10.4f %10.4f %7.4f\n", c.name, std::asin(sin_t) * 180 / kPi,
                a, ideal, expected, ratio);
  }
  std::printf(
      "  (a sliding block would accelerate at g sin(theta), 1.4 times more; with the\n"
      "  kRollingBall conversion the tilt is 7/5 larger so that a = force / mass)\n\n");

  std::printf("wall hit (right edge, level board):\n  %-10s %14s %22s\n", "speed m/s",
              "restitution", "after spin is taken");
  for (double v : {0.03, 0.1, 0.3, 0.6}) {
    double e = 0, settled = 0;
    Bounce(v, &e, &settled);
    std::printf("  %-10.2f %14.3f %22.3f\n", v, e, settled);
  }
  std::printf(
      "  (the marble keeps its top-spin through the hit; the board's friction then\n"
      "  brings it to rolling at 5/7 (0.4 - e) of the speed: 0.21 for e = 0.7)\n\n");

  {
    auto r = rig::MazeRig::Create(OpenBoard(), Exact());
    rig::MazeRig& m = **r;
    for (int k = 0; k < 60; ++k) m.Step({0, 0});
    const double drift = (m.true_state().position - Eigen::Vector2d(0.5, 0.5)).norm();
    std::printf("level board, 2 s at rest: drift %.2e m\n", drift);
    if (drift > 1e-4) ok = false;

    m.Reset(MazeState{.position = {0.5, 0.5}});
    double t90 = -1;
    const double target =
        rig::ForceToTilt({0.007, 0}, 0.0084, 9.81, rig::TiltConversion::kRollingBall, 0.1745)
            .about_y;
    for (int k = 0; k < 30 && t90 < 0; ++k) {
      m.Step({0.007, 0});
      if (m.tilt().about_y >= 0.9 * target) t90 = m.time();
    }
    std::printf(
        "servo: level to %.2f deg (7 mN) reaches 90%% within %.0f ms (%.2f rad/s, %.0f "
        "rad/s^2)\n",
        target * 180 / kPi, t90 * 1000, m.options().servo_speed, m.options().servo_acceleration);
  }
  std::printf("%s\n", ok ? "ok" : "FAILED: the roll or the rest is off");
  return ok ? 0 : 1;
}
