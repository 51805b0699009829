// The scripted joystick (see demo_player.h).
#include "drivers/dog/sim/demo_player.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <utility>

#include "drivers/dog/kinematics.h"
#include "drivers/dog/sim/body_controller.h"
#include "drivers/dog/sim/step_execution.h"
#include "drivers/dog/sim/step_geometry.h"

namespace trajlib::dog::sim {
namespace {

// Minimum jerk: 0 at 0, 1 at 1, zero velocity and acceleration at both ends.
double MinJerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 + u * (-15 + 6 * u));
}

std::string Vec(const Eigen::Vector3d& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return buf;
}

std::string Num(double v, const char* format = "%.3f") {
  char buf[48];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string LegSet(const std::array<bool, kNumLegs>& legs) {
  std::string s;
  for (Leg leg : kAllLegs) {
    if (!legs[leg]) continue;
    if (!s.empty()) s.append(", ");
    s.append(LegName(leg));
  }
  return s;
}

Status Refuse(const DemoScript& script, int i, std::string_view what) {
  std::string m = DescribeCommand(script, i);
  m.append(": ");
  m.append(what);
  return Status::FailedPrecondition(std::move(m));
}

// Roll, pitch, yaw (rad) of `r` = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Vector3d RollPitchYaw(const Eigen::Matrix3d& r) {
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
}

Eigen::Matrix3d FromRollPitchYaw(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The feet with every lifted foot put on the terrain under it (for the body orientation).
Vector12d GroundedFeet(const DemoPose& p, const Heightmap& terrain) {
  Vector12d feet = p.feet;
  for (Leg leg : kAllLegs) {
    if (!p.down[leg])
      feet[3 * leg + 2] = terrain.Height(feet[3 * leg], feet[3 * leg + 1]) + kFootRadius;
  }
  return feet;
}

StatusOr<Eigen::Vector3d> TerrainPoint(const Heightmap& terrain, double x, double y, double z,
                                       const DemoScript& script, int i) {
  if (!terrain.Contains(x, y)) {
    return Status::InvalidArgument(DescribeCommand(script, i) + ": (" + Num(x) + ", " + Num(y) +
                                   ") is off the terrain");
  }
  return Eigen::Vector3d(x, y, terrain.Height(x, y) + kFootRadius + z);
}

// The state after command i from the state before it.
StatusOr<DemoPose> Apply(const DemoScript& script, int i, const Heightmap& terrain, DemoPose p) {
  const DemoCommand& c = script.commands[static_cast<size_t>(i)];
  const auto foot = [&p](Leg leg) { return p.feet.segment<3>(3 * leg); };
  // dx, dy along the trunk's heading and to its left, dz up.
  const auto move_trunk = [&c, &p]() {
    const double yaw = RollPitchYaw(p.trunk.linear()).z();
    p.trunk.translation() += Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                 Eigen::Vector3d(c.translation.x(), c.translation.y(), 0) +
                             Eigen::Vector3d(0, 0, c.translation.z());
  };
  switch (c.kind) {
    case DemoCommandKind::kBody: {
      move_trunk();
      p.trunk.linear() = FromRollPitchYaw(RollPitchYaw(p.trunk.linear()) + c.rotation);
      return p;
    }
    case DemoCommandKind::kShift: {
      for (Leg leg : kAllLegs) {
        if (c.support[leg] && !p.down[leg]) {
          return Refuse(
              script, i,
              std::string("shifts onto ") + std::string(LegName(leg)) + ", which is lifted");
        }
      }
      int n = 0, off = 0;
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      for (Leg leg : kAllLegs) {
        if (c.support[leg]) {
          centroid += p.feet.segment<2>(3 * leg);
          ++n;
        } else {
          off = leg;
        }
      }
      centroid /= n;
      const Eigen::Vector2d from = p.trunk.translation().head<2>();
      const Eigen::Vector2d xy =
          n == 4 ? centroid
                 : EnterTriangle(from, centroid, SupportTriangle(p.feet, static_cast<Leg>(off)),
                                 c.margin);
      Eigen::Quaterniond q(p.trunk.linear());
      if (c.orient) q = BodyOrientation(GroundedFeet(p, terrain));
      p.trunk.linear() = q.normalized().toRotationMatrix();
      p.trunk.translation().head<2>() = xy;
      if (c.shift_height.has_value()) {
        p.trunk.translation().z() = BodyHeight(terrain, xy, q, *c.shift_height);
      }
      return p;
    }
    case DemoCommandKind::kLift: {
      if (!p.down[c.leg]) return Refuse(script, i, "the foot is lifted already");
      for (Leg leg : kAllLegs) {
        if (!p.down[leg]) {
          return Refuse(
              script, i,
              std::string(LegName(leg)) + " is lifted: put it down first (one foot at a time)");
        }
      }
      p.feet[3 * c.leg + 2] += c.lift_height;
      p.down[c.leg] = false;
      return p;
    }
    case DemoCommandKind::kFoot: {
      if (p.down[c.leg]) return Refuse(script, i, "the foot is on the ground: lift it first");
      move_trunk();
      Eigen::Vector3d target;
      if (c.frame == FootFrame::kBody) {
        target = p.trunk * c.point;
      } else {
        TRAJLIB_ASSIGN_OR_RETURN(
            target, TerrainPoint(terrain, c.point.x(), c.point.y(), c.point.z(), script, i));
      }
      p.feet.segment<3>(3 * c.leg) = target;
      return p;
    }
    case DemoCommandKind::kDown: {
      if (p.down[c.leg]) return Refuse(script, i, "the foot is on the ground already");
      const Eigen::Vector3d at = foot(c.leg);
      TRAJLIB_ASSIGN_OR_RETURN(const Eigen::Vector3d target,
                               TerrainPoint(terrain, at.x(), at.y(), c.point.z(), script, i));
      p.feet.segment<3>(3 * c.leg) = target;
      p.down[c.leg] = true;
      return p;
    }
    case DemoCommandKind::kWait:
    default:
      return p;
  }
}

DemoPose Interpolate(const DemoPose& a, const DemoPose& b, double s) {
  DemoPose p;
  p.trunk.translation() =
      a.trunk.translation() + s * (b.trunk.translation() - a.trunk.translation());
  p.trunk.linear() = Eigen::Quaterniond(a.trunk.linear())
                         .slerp(s, Eigen::Quaterniond(b.trunk.linear()))
                         .normalized()
                         .toRotationMatrix();
  p.feet = a.feet + s * (b.feet - a.feet);
  for (Leg leg : kAllLegs) p.down[leg] = a.down[leg] && b.down[leg];
  return p;
}

// Checks one commanded state along command i, `t` s into it.
Status CheckPose(const DemoScript& script, int i, double t, const DemoPose& p,
                 const DemoPlayerParams& params) {
  const Eigen::Isometry3d inv = p.trunk.inverse();
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d world = p.feet.segment<3>(3 * leg);
    Eigen::Vector3d q;
    if (SolveInverseKinematics(leg, inv * world, KneeBranch::kHome, &q)) continue;
    const Status why = InverseKinematics(leg, inv * world).status();
    return Refuse(script, i,
                  std::string("foot ") + std::string(LegName(leg)) + " at " + Vec(world) +
                      " m (world) is unreachable " + Num(t, "%.2f") +
                      " s into the command: " + why.message());
  }
  if (!params.require_static_stability || script.commands[static_cast<size_t>(i)].dynamic) {
    return Status::Ok();
  }
  for (Leg leg : kAllLegs) {
    if (p.down[leg]) continue;
    const double margin = SupportMargin(p.trunk.translation().head<2>(), p.feet, leg);
    if (margin < params.min_support_margin) {
      std::array<bool, kNumLegs> others{true, true, true, true};
      others[leg] = false;
      return Refuse(script, i,
                    "the trunk is " + Num(-margin) + " m outside the support triangle of " +
                        LegSet(others) + " " + Num(t, "%.2f") + " s into the command, with " +
                        std::string(LegName(leg)) + " lifted: shift the weight first");
    }
  }
  return Status::Ok();
}

}  // namespace

std::string DescribeCommand(const DemoScript& script, int i) {
  std::string s("commands[");
  s.append(std::to_string(i)).append("]");
  if (i < 0 || i >= static_cast<int>(script.commands.size())) return s;
  const DemoCommand& c = script.commands[static_cast<size_t>(i)];
  s.append(" (").append(DemoCommandName(c.kind));
  if (c.kind == DemoCommandKind::kLift || c.kind == DemoCommandKind::kFoot ||
      c.kind == DemoCommandKind::kDown) {
    s.append(" ").append(LegName(c.leg));
  }
  s.append(")");
  return s;
}

StatusOr<DemoPlayer> DemoPlayer::Create(const DemoScript& script, const Heightmap& terrain,
                                        const Eigen::Isometry3d& trunk, const Vector12d& feet,
                                        const DemoPlayerParams& params) {
  if (!trunk.matrix().allFinite() || !feet.allFinite()) {
    return Status::InvalidArgument("the start state is not finite");
  }
  if (terrain.empty()) return Status::InvalidArgument("empty terrain");
  if (!(params.check_period > 0)) return Status::InvalidArgument("check_period must be > 0");
  DemoPlayer player;
  player.script_ = script;
  player.params_ = params;
  DemoPose p;
  p.trunk = trunk;
  p.feet = feet;
  player.poses_.push_back(p);
  player.starts_.push_back(0.0);
  for (int i = 0; i < static_cast<int>(script.commands.size()); ++i) {
    const DemoCommand& c = script.commands[static_cast<size_t>(i)];
    if (!(c.duration > 0) || !std::isfinite(c.duration)) {
      return Refuse(script, i, "the duration must be > 0 s");
    }
    TRAJLIB_ASSIGN_OR_RETURN(DemoPose next, Apply(script, i, terrain, p));
    const int n = std::max(1, static_cast<int>(std::ceil(c.duration / params.check_period)));
    for (int k = 1; k <= n; ++k) {
      const double t = c.duration * k / n;
      TRAJLIB_RETURN_IF_ERROR(
          CheckPose(script, i, t, Interpolate(p, next, MinJerk(t / c.duration)), params));
    }
    p = next;
    player.poses_.push_back(p);
    player.starts_.push_back(player.starts_.back() + c.duration);
  }
  player.desired_ = player.poses_.front();
  const Eigen::Isometry3d inv = trunk.inverse();
  for (Leg leg : kAllLegs) {
    Eigen::Vector3d q;
    if (SolveInverseKinematics(leg, inv * Eigen::Vector3d(feet.segment<3>(3 * leg)),
                               KneeBranch::kHome, &q)) {
      player.command_.segment<3>(3 * leg) = q;
    }
  }
  return player;
}

int DemoPlayer::CommandAt(double t) const {
  // starts_ has commands() + 1 entries, increasing; the command running at t is the last whose
  // start is <= t.
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), t);
  return std::min(commands(), static_cast<int>(it - starts_.begin()) - 1);
}

DemoPose DemoPlayer::At(double t) const {
  const int i = CommandAt(std::max(0.0, t));
  if (i >= commands()) return poses_.back();
  const size_t k = static_cast<size_t>(i);
  const double d = starts_[k + 1] - starts_[k];
  return Interpolate(poses_[k], poses_[k + 1], MinJerk((t - starts_[k]) / d));
}

Vector12d DemoPlayer::Update(const Eigen::Isometry3d& measured_trunk,
                             const Vector12d& measured_joints, double dt) {
  clock_ = std::min(clock_ + dt, duration());
  index_ = clock_ >= duration() - 1e-12 ? commands() : CommandAt(clock_);
  desired_ = done() ? poses_.back() : At(clock_);

  // Appendix C, as the step executor: per stance foot, the difference between where the foot is
  // in a pose body_gain of the way from the measured to the commanded trunk and where it is in
  // the measured one.
  UpdateBodyIntegrators(measured_trunk, measured_joints, desired_.trunk, desired_.down,
                        {.form = BodyControllerForm::kAppendixC,
                         .gain = params_.body_gain,
                         .decay = params_.integrator_decay,
                         .limit = params_.integrator_limit},
                        &integrators_);
  const Eigen::Isometry3d inv = desired_.trunk.inverse();
  for (Leg leg : kAllLegs) {
    const Eigen::Vector3d target =
        inv * Eigen::Vector3d(desired_.feet.segment<3>(3 * leg)) + integrators_.segment<3>(3 * leg);
    Eigen::Vector3d q;
    if (SolveInverseKinematics(leg, target, KneeBranch::kHome, &q)) {
      command_.segment<3>(3 * leg) = q;
    } else {
      ++ik_failures_;
    }
  }
  return command_;
}

StatusOr<DemoRunResult> RunDemo(DogWorld& world, const DemoScript& script,
                                const DemoRunOptions& options) {
  const std::clock_t c0 = std::clock();
  DemoRunResult r;
  while (world.time() < options.settle_time - 1e-9) world.Step();
  TRAJLIB_ASSIGN_OR_RETURN(DemoPlayer player,
                           DemoPlayer::Create(script, world.terrain(), world.Trunk().pose,
                                              world.FootPositions(), options.player));
  const double t0 = world.time();
  const double dt = world.command_period();
  // Per leg: the foot has left the ground after the joystick lifted it and not touched down yet.
  std::array<bool, kNumLegs> airborne{};
  const auto record = [&]() {
    RecordingRow row;
    row.t = world.time() - t0;
    const TrunkState& trunk = world.Trunk();
    row.trunk_position = trunk.pose.translation();
    row.trunk_orientation = Eigen::Quaterniond(trunk.pose.linear()).normalized();
    row.q = world.JointAngles();
    const std::array<bool, kNumLegs> contact = world.FootContacts();
    const int ci = player.command_index();
    for (Leg leg : kAllLegs) {
      const bool held = player.desired().down[leg];
      const bool lowering =
          ci < player.commands() &&
          script.commands[static_cast<size_t>(ci)].kind == DemoCommandKind::kDown &&
          script.commands[static_cast<size_t>(ci)].leg == leg;
      if (!airborne[leg] && !held && !lowering && !contact[leg]) {
        airborne[leg] = true;
      } else if (airborne[leg] && contact[leg] && (held || lowering)) {
        airborne[leg] = false;
        ++r.touchdowns;
      }
      row.contact[leg] = !airborne[leg];
    }
    if (options.on_row) options.on_row(row);
    r.recording.rows.push_back(row);
  };
  record();
  std::vector<double> errors;
  int last = 0;
  while (!player.done() && !world.fallen()) {
    world.SetDesiredJoints(player.Update(world.Trunk().pose, world.JointAngles(), dt));
    world.Step();
    record();
    // Commands finished by this period.
    for (; last < player.command_index(); ++last) {
      const DemoCommand& c = script.commands[static_cast<size_t>(last)];
      if (c.kind != DemoCommandKind::kDown) continue;
      ++r.steps;
      // Where the foot was put down: its resting position, the press excluded.
      Eigen::Vector3d want = player.after(last).feet.segment<3>(3 * c.leg);
      want.z() -= c.point.z();
      errors.push_back((world.FootPositions().segment<3>(3 * c.leg) - want).norm());
    }
  }
  r.fell = world.fallen();
  r.completed = player.done() && !r.fell;
  r.duration_s = world.time() - t0;
  r.ik_failures = player.ik_failures();
  if (!errors.empty()) {
    r.max_foot_error_m = *std::max_element(errors.begin(), errors.end());
    std::nth_element(errors.begin(), errors.begin() + static_cast<long>(errors.size() / 2),
                     errors.end());
    r.median_foot_error_m = errors[errors.size() / 2];
  }
  if (r.fell) {
    r.fall_time_s = r.duration_s;
    r.fall_command = std::min(player.command_index(), player.commands() - 1);
    r.report = "fell at t = " + Num(r.fall_time_s, "%.2f") + " s during " +
               DescribeCommand(script, r.fall_command);
  } else {
    r.report = "completed " + std::to_string(player.commands()) + " commands in " +
               Num(r.duration_s, "%.2f") + " s";
  }
  r.cpu_s = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  return r;
}

}  // namespace trajlib::dog::sim
