// The barrier script generator and the link clearance (see demo_barrier.h).
#include "tests/experiments/dog/demo_barrier.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>
#include <vector>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog {
namespace {

// The MJCF collision shapes (drivers/dog/sim/mjcf_model.cc): trunk box half-sizes, the upper leg
// capsule from 0.2 of the way from the pitch joint to the knee, the lower one from the knee to
// 0.6 of the way to the foot centre.
constexpr double kTrunkHalf[3] = {0.13, 0.05, 0.03};
constexpr double kUpperRadius = 0.008;
constexpr double kLowerRadius = 0.0064;

double Round(double v, double unit) { return std::round(v / unit) * unit; }

// Distance (m) from a ball of radius `r` at `p` to the terrain surface: negative inside it. The
// surface is taken at the terrain's nodes within 3 cm (5 mm grid, error ≤ 2.5 mm).
double BallClearance(const Heightmap& terrain, const Eigen::Vector3d& p, double r) {
  if (!terrain.Contains(p.x(), p.y())) return 1e9;
  const double below = p.z() - terrain.Height(p.x(), p.y());
  if (below <= 0) return below - r;
  double best = below;
  const double res = terrain.resolution();
  const int n = static_cast<int>(std::ceil(0.03 / res));
  const int cx = static_cast<int>(std::lround((p.x() - terrain.x0()) / res));
  const int cy = static_cast<int>(std::lround((p.y() - terrain.y0()) / res));
  for (int iy = std::max(0, cy - n); iy <= std::min(terrain.ny() - 1, cy + n); ++iy) {
    for (int ix = std::max(0, cx - n); ix <= std::min(terrain.nx() - 1, cx + n); ++ix) {
      const Eigen::Vector2d xy = terrain.NodePosition(ix, iy);
      const Eigen::Vector3d s(xy.x(), xy.y(), terrain.at(ix, iy));
      best = std::min(best, (s - p).norm());
    }
  }
  return best - r;
}

double CapsuleClearance(const Heightmap& terrain, const Eigen::Vector3d& a,
                        const Eigen::Vector3d& b, double r) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.005)));
  double best = 1e9;
  for (int k = 0; k <= n; ++k) {
    best = std::min(best, BallClearance(terrain, a + (b - a) * (static_cast<double>(k) / n), r));
  }
  return best;
}

// Adds the clearance of one pose (trunk, 12 angles; `lifted` feet checked as balls) to `c`.
void AddPose(const Heightmap& terrain, const Eigen::Isometry3d& trunk, const Vector12d& q,
             const std::array<bool, kNumLegs>& lifted, double t, int command, Clearance* c) {
  double trunk_min = 1e9;
  for (int ix = 0; ix <= 13; ++ix) {
    for (int iy = 0; iy <= 2; ++iy) {
      const Eigen::Vector3d local(-kTrunkHalf[0] + ix * (2 * kTrunkHalf[0] / 13),
                                  -kTrunkHalf[1] + iy * kTrunkHalf[1], -kTrunkHalf[2]);
      trunk_min = std::min(trunk_min, BallClearance(terrain, trunk * local, 0.0));
    }
  }
  if (trunk_min < c->trunk) {
    c->trunk = trunk_min;
    c->trunk_t = t;
    c->trunk_command = command;
  }
  for (Leg leg : kAllLegs) {
    const LegPoints p = LegPointsInTrunk(leg, q.segment<3>(3 * leg));
    const Eigen::Vector3d pitch = trunk * p.pitch, knee = trunk * p.knee, foot = trunk * p.foot;
    const double upper =
        CapsuleClearance(terrain, pitch + 0.2 * (knee - pitch), knee, kUpperRadius);
    const double lower = CapsuleClearance(terrain, knee, knee + 0.6 * (foot - knee), kLowerRadius);
    const double legs = std::min(upper, lower);
    if (legs < c->legs) {
      c->legs = legs;
      c->legs_t = t;
      c->legs_command = command;
      c->legs_leg = std::string(LegName(leg));
    }
    if (lifted[leg]) {
      const double f = BallClearance(terrain, foot, kFootRadius);
      if (f < c->feet) {
        c->feet = f;
        c->feet_t = t;
        c->feet_command = command;
      }
    }
  }
}

// The point of triangle `t` (counter-clockwise or not) `margin` inside every edge that is
// closest to `want`; the incentre when the inset triangle is empty.
Eigen::Vector2d InsetClosest(const std::array<Eigen::Vector2d, 3>& t, double margin,
                             const Eigen::Vector2d& want) {
  const double area2 =
      (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[1] - t[0]).y() * (t[2] - t[0]).x();
  const double sign = area2 >= 0 ? 1.0 : -1.0;
  // Inward normals and offsets: n_i . p >= d_i inside.
  std::array<Eigen::Vector2d, 3> n;
  std::array<double, 3> d;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d e = t[(i + 1) % 3] - t[i];
    n[i] = sign * Eigen::Vector2d(-e.y(), e.x()).normalized();
    d[i] = n[i].dot(t[i]) + margin;
  }
  // Inset vertices: intersections of consecutive offset lines.
  std::array<Eigen::Vector2d, 3> v;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 2) % 3;  // the edge before vertex i
    Eigen::Matrix2d m;
    m.row(0) = n[j].transpose();
    m.row(1) = n[i].transpose();
    v[i] = m.inverse() * Eigen::Vector2d(d[j], d[i]);
  }
  bool empty = false;
  for (int i = 0; i < 3; ++i) {
    if (n[(i + 1) % 3].dot(v[i]) < d[(i + 1) % 3] - 1e-12) empty = true;
  }
  const double a = (t[1] - t[2]).norm(), b = (t[2] - t[0]).norm(), cc = (t[0] - t[1]).norm();
  const Eigen::Vector2d incentre = (a * t[0] + b * t[1] + cc * t[2]) / (a + b + cc);
  if (empty) return incentre;
  bool inside = true;
  for (int i = 0; i < 3; ++i) inside = inside && n[i].dot(want) >= d[i];
  if (inside) return want;
  Eigen::Vector2d best = v[0];
  double best_d = 1e9;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d p = v[i], q = v[(i + 1) % 3];
    const double s =
        std::clamp((want - p).dot(q - p) / std::max(1e-12, (q - p).squaredNorm()), 0.0, 1.0);
    const Eigen::Vector2d c = p + s * (q - p);
    if ((c - want).norm() < best_d) {
      best_d = (c - want).norm();
      best = c;
    }
  }
  return best;
}

using Step = BarrierFootstep;

// Stride-limited crawl steps (order FL, HR, FR, HL, only the legs in `targets`) that bring each
// foot to its target x.
void CrawlTo(const std::array<double, kNumLegs>& targets, const std::array<bool, kNumLegs>& legs,
             double stride, bool even, std::array<double, kNumLegs>* x, std::vector<Step>* out) {
  constexpr std::array<Leg, kNumLegs> kOrder = {kFL, kHR, kFR, kHL};
  if (even) {
    // The same number of steps, each leg's distance split into equal ones.
    std::array<double, kNumLegs> step{};
    for (Leg leg : kAllLegs) {
      const double d = targets[leg] - (*x)[leg];
      const int n = static_cast<int>(std::ceil(std::abs(d) / stride - 1e-9));
      step[leg] = legs[leg] && n > 0 ? d / n : 0.0;
    }
    for (int round = 0; round < 100; ++round) {
      bool moved = false;
      for (Leg leg : kOrder) {
        if (!legs[leg] || std::abs((*x)[leg] - targets[leg]) < 1e-6) continue;
        const double left = targets[leg] - (*x)[leg];
        const double to =
            std::abs(left) <= std::abs(step[leg]) + 1e-9 ? targets[leg] : (*x)[leg] + step[leg];
        out->push_back({leg, to});
        (*x)[leg] = to;
        moved = true;
      }
      if (!moved) return;
    }
    return;
  }
  for (int round = 0; round < 100; ++round) {
    bool moved = false;
    for (Leg leg : kOrder) {
      if (!legs[leg] || std::abs((*x)[leg] - targets[leg]) < 1e-6) continue;
      const double to = (*x)[leg] + std::clamp(targets[leg] - (*x)[leg], -stride, stride);
      out->push_back({leg, to});
      (*x)[leg] = to;
      moved = true;
    }
    if (!moved) return;
  }
}

// Pitch and roll (rad, model.h: positive pitch tips the nose down, positive roll lifts the left
// side) of a trunk heading +x.
double PitchOf(const Eigen::Isometry3d& trunk) {
  const Eigen::Vector3d fwd = trunk.linear().col(0);
  return std::atan2(-fwd.z(), std::hypot(fwd.x(), fwd.y()));
}
double RollOf(const Eigen::Isometry3d& trunk) {
  const Eigen::Matrix3d& r = trunk.linear();
  return std::atan2(r(2, 1), r(2, 2));
}

// Player parameters that check nothing but the order of lifts and downs.
sim::DemoPlayerParams NoChecks() {
  sim::DemoPlayerParams p;
  p.require_static_stability = false;
  return p;
}

}  // namespace

StatusOr<BarrierShape> FindBarrier(const Heightmap& terrain) {
  const int iy = static_cast<int>(std::lround((0.0 - terrain.y0()) / terrain.resolution()));
  if (iy < 0 || iy >= terrain.ny()) return Status::FailedPrecondition("y = 0 is off the terrain");
  BarrierShape b;
  double top = 0;
  for (int ix = 0; ix < terrain.nx(); ++ix) top = std::max(top, terrain.at(ix, iy));
  if (top <= 0.001) return Status::FailedPrecondition("no barrier along y = 0");
  double sum = 0;
  int count = 0;
  bool begun = false;
  for (int ix = 0; ix < terrain.nx(); ++ix) {
    const double x = terrain.NodePosition(ix, iy).x(), z = terrain.at(ix, iy);
    if (z >= top - 0.001) {
      sum += x;
      ++count;
    }
    if (z > 0.001) {
      if (!begun) b.x_begin = x;
      begun = true;
      b.x_end = x;
    }
  }
  b.x = sum / count;
  b.height = top;
  return b;
}

Clearance CommandedClearance(const sim::DemoPlayer& player, const Heightmap& terrain, double from_s,
                             double to_s) {
  Clearance c;
  for (double t = std::max(0.0, from_s); t <= to_s + 1e-9; t += 0.02) {
    const sim::DemoPose pose = player.At(t);
    const StatusOr<Vector12d> q = InverseKinematics(pose.trunk, pose.feet);
    if (!q.ok()) continue;
    const int command = player.CommandAt(t);
    std::array<bool, kNumLegs> lifted{};
    if (command < player.commands()) {
      const sim::DemoCommand& cmd = player.script().commands[static_cast<size_t>(command)];
      // A foot being carried (not while it rises from or comes down onto the ground).
      for (Leg leg : kAllLegs) {
        lifted[leg] = !pose.down[leg] && cmd.kind == sim::DemoCommandKind::kFoot;
      }
    }
    AddPose(terrain, pose.trunk, *q, lifted, t, command, &c);
  }
  return c;
}

Clearance RecordedClearance(const Recording& recording, const Heightmap& terrain) {
  Clearance c;
  for (const RecordingRow& row : recording.rows) {
    std::array<bool, kNumLegs> lifted{};
    for (Leg leg : kAllLegs) lifted[leg] = !row.contact[leg];
    AddPose(terrain, TrunkPose(row), row.q, lifted, row.t, -1, &c);
  }
  return c;
}

std::vector<BarrierFootstep> BarrierFootsteps(const BarrierShape& barrier,
                                              const Vector12d& start_feet,
                                              const BarrierScriptParams& p) {
  std::array<double, kNumLegs> x{};
  for (Leg leg : kAllLegs) x[leg] = start_feet(3 * leg);
  const double xb = barrier.x;
  // The footstep sequence, phase by phase; `raised` marks the steps taken with the trunk at the
  // crossing height, `pitch` their trunk pitch.
  std::vector<Step> steps;
  std::vector<double> pitch;
  const std::array<bool, kNumLegs> all = {true, true, true, true};
  const std::array<bool, kNumLegs> front = {true, true, false, false};
  const std::array<bool, kNumLegs> hind = {false, false, true, true};
  auto phase = [&](double ph) { pitch.resize(steps.size(), ph); };
  const double fb = xb - p.front_before;
  CrawlTo({fb, fb, fb - p.approach_stance + p.approach_hl_ahead, fb - p.approach_stance}, all,
          p.stride, p.even_strides, &x, &steps);
  phase(0.0);
  steps.push_back({kFL, xb + p.front_after});
  steps.push_back({kFR, xb + p.front_after});
  x[kFL] = x[kFR] = xb + p.front_after;
  phase(p.front_pitch);
  CrawlTo({0, 0, xb - p.hind_before, xb - p.hind_before}, hind, p.stride, p.even_strides, &x,
          &steps);
  CrawlTo({xb + p.front_beyond, xb + p.front_beyond, 0, 0}, front, p.stride, p.even_strides, &x,
          &steps);
  phase(0.0);
  if (p.hind_on_top) {
    // HR stands on the wall's top while HL crosses (the support triangle then reaches back to the
    // wall, and the standing HL knee stays behind it), then steps down beyond it.
    steps.push_back({kHR, xb - p.top_back});
    steps.push_back({kHL, xb + p.hind_after});
    steps.push_back({kHR, xb + p.hind_after});
  } else {
    steps.push_back({kHR, xb + p.hind_after});
    steps.push_back({kHL, xb + p.hind_after});
  }
  x[kHL] = x[kHR] = xb + p.hind_after;
  phase(p.hind_pitch);
  const double stance = start_feet(3 * kFL) - start_feet(3 * kHL);
  CrawlTo({p.end_front_x, p.end_front_x, p.end_front_x - stance, p.end_front_x - stance}, all,
          p.stride, p.even_strides, &x, &steps);
  phase(0.0);

  return steps;
}

sim::DemoScript BarrierScript(const Heightmap& terrain, const BarrierShape& barrier,
                              const Eigen::Isometry3d& trunk, const Vector12d& start_feet,
                              const BarrierScriptParams& p, int* refused, std::string* why) {
  if (refused != nullptr) *refused = 0;
  std::array<double, kNumLegs> y{};
  for (Leg leg : kAllLegs) y[leg] = start_feet(3 * leg + 1);
  const std::vector<Step> steps = BarrierFootsteps(barrier, start_feet, p);

  sim::DemoScript script;
  Vector12d feet = start_feet;
  Eigen::Isometry3d now = trunk;  // the commanded trunk after the steps so far
  const double base_lo = barrier.x_begin - p.raise_within, base_hi = barrier.x_end + p.raise_within;
  for (size_t k = 0; k < steps.size(); ++k) {
    const Step& s = steps[k];
    const Eigen::Vector3d from = feet.segment<3>(3 * s.leg);
    const Eigen::Vector3d target(s.x, y[s.leg], terrain.Height(s.x, y[s.leg]) + kFootRadius);
    // The trunk's aim: halfway between the feet's centroids before and after the step.
    Vector12d after = feet;
    after.segment<3>(3 * s.leg) = target;
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (Leg leg : kAllLegs) {
      centroid += 0.125 * (feet.segment<2>(3 * leg) + after.segment<2>(3 * leg));
    }
    std::array<Eigen::Vector2d, 3> tri;
    {
      int i = 0;
      for (Leg leg : kAllLegs) {
        if (leg != s.leg) tri[static_cast<size_t>(i++)] = feet.segment<2>(3 * leg);
      }
    }
    // Carry height: the foot's lowest point `clearance` above the highest terrain on its way.
    double top = std::max(from.z(), target.z()) - kFootRadius;
    for (int i = 0; i <= 40; ++i) {
      const double xi = from.x() + (target.x() - from.x()) * i / 40.0;
      for (double dx : {-kFootRadius, 0.0, kFootRadius}) {
        if (terrain.Contains(xi + dx, y[s.leg]))
          top = std::max(top, terrain.Height(xi + dx, y[s.leg]));
      }
    }
    const double carry = top + kFootRadius + p.clearance;
    const bool high = carry - from.z() > p.high_step;

    // The variants, in the order tried.
    struct Variant {
      double margin, nudge, nudge2, z, pitch, roll, drop2 = 0;
      bool move_first = false;
      double side = 0;   // m, the trunk's aim moved sideways (world y), away from the carried leg
      double lunge = 0;  // m, the trunk's forward lunge onto the landing foot (front legs)
    };
    std::vector<Variant> variants;
    const double lo = now.translation().x() - kTrunkHalf[0] - 0.05;
    const double hi = std::max(now.translation().x(), centroid.x()) + kTrunkHalf[0] + 0.05;
    const bool raise = high || (hi > base_lo && lo < base_hi);
    const double flat_z = raise ? p.crossing_height : kHomeTrunkHeight - 0.0004;
    if (!high) {
      for (double margin : {p.margin, p.margin + 0.01, p.margin - 0.005}) {
        for (double nudge : {0.0, 0.015, -0.015, 0.03, -0.03, 0.045, -0.045}) {
          for (double z : {flat_z, flat_z - 0.01, flat_z + 0.01}) {
            variants.push_back({margin, nudge, 0.0, z, 0.0, 0.0});
          }
        }
      }
    } else {
      // Raising the carried leg's end of the trunk (front: nose up, negative pitch) and its side.
      const double up_end = -FrontSign(s.leg), up_side = LeftSign(s.leg);
      const std::vector<double> no_lunge = {0.0};
      const std::vector<double>& lunges = IsFront(s.leg) ? p.front_lunges : no_lunge;
      for (double margin : {p.margin, p.margin - 0.01}) {
        for (double side : p.side_shifts) {
          for (double z : {p.crossing_height, p.crossing_height + 0.01, p.crossing_height - 0.01,
                           p.crossing_height + 0.02, p.crossing_height - 0.02}) {
            for (double lunge : lunges) {
              for (double pitch : {0.0, 0.1, 0.2, 0.3, -0.1}) {
                for (double roll : {0.0, 0.08, 0.15}) {
                  for (double nudge : {0.0, -0.02, 0.02, -0.04, 0.04, -0.06, 0.06, -0.09, -0.12}) {
                    for (double nudge2 : {0.0, 0.03, 0.06, 0.09, -0.03}) {
                      for (double drop2 : {0.0, 0.015}) {
                        for (bool first : {false, true}) {
                          variants.push_back({margin, nudge, nudge2, z, up_end * pitch,
                                              up_side * roll, drop2, first, -up_side * side,
                                              lunge});
                        }
                      }
                    }
                  }
                }
              }
            }
          }
        }
      }
    }

    auto body_to = [&](const Eigen::Isometry3d& from_pose, const Eigen::Vector2d& xy, double z,
                       double pitch, double roll, std::vector<sim::DemoCommand>* cmds) {
      sim::DemoCommand body;
      body.kind = sim::DemoCommandKind::kBody;
      // Fine rounding: the script's body moves are relative, and their errors add up.
      body.translation = Eigen::Vector3d(Round(xy.x() - from_pose.translation().x(), 1e-7),
                                         Round(xy.y() - from_pose.translation().y(), 1e-7),
                                         Round(z - from_pose.translation().z(), 1e-7));
      body.rotation = Eigen::Vector3d(Round(roll - RollOf(from_pose), 1e-7),
                                      Round(pitch - PitchOf(from_pose), 1e-7), 0);
      body.duration = p.shift_time;
      cmds->push_back(body);
    };
    auto foot_to = [&](const Eigen::Vector3d& to_world, const Eigen::Vector3d& from_world,
                       std::vector<sim::DemoCommand>* cmds) {
      sim::DemoCommand foot;
      foot.kind = sim::DemoCommandKind::kFoot;
      foot.leg = s.leg;
      foot.frame = sim::FootFrame::kTerrain;
      const double rest = terrain.Height(to_world.x(), to_world.y()) + kFootRadius;
      foot.point = Eigen::Vector3d(Round(to_world.x(), 1e-4), Round(to_world.y(), 1e-4),
                                   Round(to_world.z() - rest, 1e-4));
      foot.duration =
          Round(std::max(p.min_carry_time, (to_world - from_world).norm() / p.carry_speed), 0.01);
      cmds->push_back(foot);
    };

    std::vector<sim::DemoCommand> chosen;
    Eigen::Isometry3d chosen_end = now;
    Vector12d chosen_feet = after;
    bool accepted = false;
    std::string first_why;
    int best_at = -1;
    double best_clear = -1e9;
    for (const Variant& v : variants) {
      const Eigen::Vector2d aim =
          InsetClosest(tri, v.margin, centroid + Eigen::Vector2d(v.nudge, v.side));
      std::vector<sim::DemoCommand> cmds;
      body_to(now, aim, v.z, v.pitch, v.roll, &cmds);
      sim::DemoCommand lift;
      lift.kind = sim::DemoCommandKind::kLift;
      lift.leg = s.leg;
      lift.duration = p.lift_time;
      if (!high) {
        // A flat step: straight up, across, down.
        lift.lift_height = Round(std::max(0.02, carry - from.z()), 1e-4);
        cmds.push_back(lift);
        const Eigen::Vector3d up = from + Eigen::Vector3d(0, 0, lift.lift_height);
        foot_to(Eigen::Vector3d(target.x(), target.y(), up.z()), up, &cmds);
      } else {
        // Over the wall: a little up, then in under the hip (the hip roll cannot hold a high
        // foot far out) and up to the carrying height just before the wall's top, across it,
        // down and forward to a hover beyond it; the trunk may move on (nudge2) before the foot
        // goes out and down to a low hover over its foothold.
        lift.lift_height = p.low_lift;
        cmds.push_back(lift);
        const double yin = aim.y() + LeftSign(s.leg) * p.carry_y;
        const double dir = target.x() > from.x() ? 1.0 : -1.0;
        const Eigen::Vector3d a = from + Eigen::Vector3d(0, 0, p.low_lift);
        const Eigen::Vector3d b(barrier.x - dir * p.top_half, yin, carry);
        const Eigen::Vector3d c(barrier.x + dir * p.top_half, yin, carry);
        const Eigen::Vector3d d(target.x(), yin, target.z() + p.hover);
        const Eigen::Vector3d e(target.x(), target.y(), target.z() + p.low_lift);
        auto move = [&]() {
          if (v.nudge2 == 0 && v.drop2 == 0) return;
          Eigen::Isometry3d at_aim = Eigen::Isometry3d::Identity();
          at_aim.linear() = (Eigen::AngleAxisd(v.pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(v.roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
          at_aim.translation() = Eigen::Vector3d(aim.x(), aim.y(), v.z);
          const Eigen::Vector2d aim2 =
              InsetClosest(tri, v.margin, aim + Eigen::Vector2d(v.nudge2, 0.0));
          body_to(at_aim, aim2, v.z - v.drop2, v.pitch, v.roll, &cmds);
        };
        // A foothold on the wall's top: up to the carrying height before it, then straight to
        // `low_lift` above the foothold.
        const bool onto_top = std::abs(target.x() - barrier.x) < p.top_half;
        if (v.move_first) move();
        foot_to(b, a, &cmds);
        if (onto_top) {
          if (!v.move_first) move();
          foot_to(e, b, &cmds);
        } else {
          foot_to(c, b, &cmds);
          foot_to(d, c, &cmds);
          if (!v.move_first) move();
          foot_to(e, d, &cmds);
          if (v.lunge > 0) {
            // The trunk falls forward onto the landing foot (DemoCommand: a lunge).
            cmds.back().translation = Eigen::Vector3d(Round(v.lunge, 1e-4), 0, 0);
            cmds.back().duration = p.lunge_time;
            cmds.back().dynamic = true;
          }
        }
      }
      sim::DemoCommand down;
      down.kind = sim::DemoCommandKind::kDown;
      down.leg = s.leg;
      down.point.z() = -sim::kDownPress;
      down.duration = p.down_time;
      if (v.lunge > 0) {
        down.duration = p.lunge_down_time;
        down.dynamic = true;
      }
      cmds.push_back(down);

      sim::DemoScript trial;
      trial.commands = cmds;
      if (chosen.empty()) chosen = cmds;
      StatusOr<sim::DemoPlayer> player = sim::DemoPlayer::Create(trial, terrain, now, feet);
      if (player.ok()) {
        // The same from trunks `reach_margin` off along each axis: the measured start differs
        // from the commanded one by millimetres, and every relative body move carries that along.
        for (const Eigen::Vector3d& off :
             {Eigen::Vector3d(0, 0, p.reach_margin), Eigen::Vector3d(0, 0, -p.reach_margin),
              Eigen::Vector3d(p.reach_margin, 0, 0), Eigen::Vector3d(-p.reach_margin, 0, 0),
              Eigen::Vector3d(0, p.reach_margin, 0), Eigen::Vector3d(0, -p.reach_margin, 0)}) {
          Eigen::Isometry3d moved = now;
          moved.translation() += off;
          const StatusOr<sim::DemoPlayer> robust =
              sim::DemoPlayer::Create(trial, terrain, moved, feet);
          if (!robust.ok()) {
            player = robust.status();
            break;
          }
        }
      }
      auto describe = [&](const std::string& what) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      " [margin %.3f nudge %.3f/%.3f%s side %.3f z %.3f-%.3f pitch %.2f roll %.2f "
                      "lunge %.3f]",
                      v.margin, v.nudge, v.nudge2, v.move_first ? " first" : "", v.side, v.z,
                      v.drop2, v.pitch, v.roll, v.lunge);
        return what + buf;
      };
      if (!player.ok()) {
        // The variant that got furthest is the one reported.
        const std::string m = player.status().message();
        int at = 0;
        if (m.rfind("commands[", 0) == 0) at = std::atoi(m.c_str() + 9);
        if (at > best_at) {
          best_at = at;
          first_why = describe(m);
        }
        continue;
      }
      const Clearance c = CommandedClearance(*player, terrain, 0.0, player->duration());
      if (std::min({c.trunk, c.legs, c.feet}) < p.min_clearance ||
          c.trunk < p.min_trunk_clearance) {
        const double worst = std::min({c.trunk, c.legs, c.feet});
        if (best_at < 1000 || worst > best_clear) {
          best_at = 1000;
          best_clear = worst;
          first_why = "clearance trunk " + std::to_string(c.trunk) + " legs " +
                      std::to_string(c.legs) + " (" + c.legs_leg + ", " +
                      sim::DescribeCommand(trial, c.legs_command) + ") feet " +
                      std::to_string(c.feet);
          first_why = describe(first_why);
        }
        continue;
      }
      chosen = std::move(cmds);
      chosen_end = player->after(player->commands() - 1).trunk;
      chosen_feet = player->after(player->commands() - 1).feet;
      accepted = true;
      break;
    }
    if (!accepted) {
      if (refused != nullptr) ++*refused;
      if (why != nullptr) {
        *why += "\n  step " + std::to_string(k) + " (" + std::string(LegName(s.leg)) +
                " to x = " + std::to_string(s.x) + "): " + first_why;
      }
      // Keep going from where the first variant would leave the trunk.
      sim::DemoScript trial;
      trial.commands = chosen;
      StatusOr<sim::DemoPlayer> player =
          sim::DemoPlayer::Create(trial, terrain, now, feet, NoChecks());
      if (player.ok()) {
        chosen_end = player->after(player->commands() - 1).trunk;
        chosen_feet = player->after(player->commands() - 1).feet;
      }
    }
    script.commands.insert(script.commands.end(), chosen.begin(), chosen.end());
    feet = chosen_feet;
    now = chosen_end;
  }
  sim::DemoCommand square;
  square.kind = sim::DemoCommandKind::kShift;
  square.support.fill(true);
  square.duration = p.shift_time;
  script.commands.push_back(square);
  sim::DemoCommand wait;
  wait.kind = sim::DemoCommandKind::kWait;
  wait.duration = 0.5;
  script.commands.push_back(wait);
  return script;
}

}  // namespace trajlib::dog
