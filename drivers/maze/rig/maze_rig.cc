// The MuJoCo hardware stand-in of the marble maze.
#include "drivers/maze/rig/maze_rig.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

namespace trajlib::maze::rig {
namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

int Id(const mjModel* m, mjtObj type, const char* name) { return mj_name2id(m, type, name); }

// MuJoCo's warnings (an unstable simulation, a full contact buffer) go to the program's standard
// error with its other diagnostics, not to a MUJOCO_LOG.TXT in the working directory.
void WarnToStderr(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

// Parses MJCF text through MuJoCo's virtual file system (no temporary file).
StatusOr<mjModel*> LoadFromString(const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* kName = "trajlib_maze_rig.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(xml.size())) != 0) {
    return Status::Internal("MuJoCo: cannot make the model's in-memory file");
  }
  const int index = mj_findFileVFS(vfs.get(), kName);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mju_user_warning = WarnToStderr;
  mjModel* m = mj_loadXML(kName, vfs.get(), error, sizeof error);
  mj_deleteVFS(vfs.get());
  if (m == nullptr) {
    std::string msg = "MuJoCo rejected the rig model: ";
    msg.append(error);
    return Status::Internal(msg);
  }
  return m;
}

}  // namespace

Status ValidateRigOptions(const RigOptions& o) {
  TRAJLIB_RETURN_IF_ERROR(ValidateRigPhysics(o.physics));
  TRAJLIB_RETURN_IF_ERROR(ValidateCameraOptions(o.camera));
  if (!std::isfinite(o.known_mass) || o.known_mass <= 0) {
    return Status::InvalidArgument("rig known_mass must be positive and finite");
  }
  if (!std::isfinite(o.max_tilt) || o.max_tilt <= 0 || o.max_tilt >= 1.5) {
    return Status::InvalidArgument("rig max_tilt must be in (0, 1.5) rad");
  }
  if (!std::isfinite(o.servo_speed) || o.servo_speed <= 0) {
    return Status::InvalidArgument("rig servo_speed must be positive and finite");
  }
  if (!std::isfinite(o.servo_acceleration) || o.servo_acceleration <= 0) {
    return Status::InvalidArgument("rig servo_acceleration must be positive and finite");
  }
  return Status::Ok();
}

// A servo's setpoint: angle (rad) and its rate (rad/s).
struct Profile {
  double angle = 0;
  double speed = 0;
};

struct MazeRig::Impl {
  Layout layout;
  RigOptions options;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  Camera camera;
  int ball_body = -1, board_body = -1, ball_geom = -1;
  int qpos_x = -1, qpos_y = -1, qpos_ball = -1, dof_ball = -1;
  int servo_x = -1, servo_y = -1;
  std::vector<char> is_wall;       // per geom: a wall or an edge
  std::vector<char> wall_contact;  // per geom: touching the ball after the last physics step
  Tilt target;                     // the conversion's angles
  Profile profile_x, profile_y;    // the servos' setpoints moving toward them
  StepResult taken;                // the event that took the marble, kNone while it rolls

  Impl(const Layout& l, const RigOptions& o, Camera c)
      : layout(l), options(o), camera(std::move(c)) {}

  Eigen::Vector2d Centre() const { return {layout.width / 2, layout.height / 2}; }

  // The marble's true state in board coordinates.
  MazeState BoardState() const {
    const mjData* d = data.get();
    const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(d->xmat +
                                                                           9 * board_body);
    const Eigen::Map<const Eigen::Vector3d> o(d->xpos + 3 * board_body);
    const Eigen::Map<const Eigen::Vector3d> p(d->xpos + 3 * ball_body);
    mjtNum ball_vel[6], board_vel[6];  // [angular; linear], world frame
    mj_objectVelocity(model.get(), d, mjOBJ_BODY, ball_body, ball_vel, 0);
    mj_objectVelocity(model.get(), d, mjOBJ_BODY, board_body, board_vel, 0);
    const Eigen::Vector3d w_board(board_vel[0], board_vel[1], board_vel[2]);
    const Eigen::Vector3d v_ball(ball_vel[3], ball_vel[4], ball_vel[5]);
    // Velocity relative to the board's frame (its origin is on both hinge axes, at rest).
    const Eigen::Vector3d local = R.transpose() * (p - o);
    const Eigen::Vector3d v_local = R.transpose() * (v_ball - w_board.cross(p - o));
    MazeState s;
    s.position = local.head<2>() + Centre();
    s.velocity = v_local.head<2>();
    return s;
  }

  // Events at the marble's current position: the first hole it is in, else the goal.
  void CheckEvents(const MazeState& s) {
    for (size_t i = 0; i < layout.holes.size(); ++i) {
      if ((s.position - layout.holes[i].center).norm() < layout.holes[i].radius) {
        taken.event = MazeEvent::kHole;
        taken.hole = static_cast<int>(i);
        taken.state = s;
        return;
      }
    }
    if ((s.position - layout.goal_center).norm() < layout.goal_radius) {
      taken.event = MazeEvent::kGoal;
      taken.hole = -1;
      taken.state = s;
    }
  }

  // Counts walls the marble has started touching in this physics step.
  int NewWallContacts() {
    std::vector<char> now(is_wall.size(), 0);
    const mjData* d = data.get();
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const int other = c.geom1 == ball_geom ? c.geom2 : c.geom2 == ball_geom ? c.geom1 : -1;
      if (other >= 0 && is_wall[other] && c.dist < 0) now[other] = 1;
    }
    int hits = 0;
    for (size_t g = 0; g < now.size(); ++g) hits += now[g] && !wall_contact[g] ? 1 : 0;
    wall_contact.swap(now);
    return hits;
  }

  // One step of a time-optimal move toward `target` within the speed and acceleration limits
  // (the "square-root" profile: the speed that can still stop at the target).
  static void Advance(Profile* p, double target, double vmax, double amax, double dt) {
    const double e = target - p->angle;
    const double v_want = std::copysign(std::min(vmax, std::sqrt(2 * amax * std::abs(e))), e);
    p->speed += std::clamp(v_want - p->speed, -amax * dt, amax * dt);
    const double step = p->speed * dt;
    if (std::abs(e) <= std::abs(step) && std::abs(p->speed) <= 2 * amax * dt) {
      p->angle = target;  // arrived: no chatter around the target
      p->speed = 0;
    } else {
      p->angle += step;
    }
  }
};

StatusOr<std::unique_ptr<MazeRig>> MazeRig::Create(const Layout& layout,
                                                   const RigOptions& options) {
  TRAJLIB_RETURN_IF_ERROR(ValidateRigOptions(options));
  const double timestep = options.camera.period / options.physics.steps_per_frame;
  TRAJLIB_ASSIGN_OR_RETURN(std::string xml, RigMjcf(layout, options.physics, timestep));
  TRAJLIB_ASSIGN_OR_RETURN(mjModel * m, LoadFromString(xml));
  TRAJLIB_ASSIGN_OR_RETURN(Camera camera, Camera::Create(options.camera));
  auto impl = std::make_unique<Impl>(layout, options, std::move(camera));
  impl->model.reset(m);
  impl->data.reset(mj_makeData(m));
  if (impl->data == nullptr) return Status::Internal("MuJoCo: cannot allocate the rig's data");
  impl->ball_body = Id(m, mjOBJ_BODY, "ball");
  impl->board_body = Id(m, mjOBJ_BODY, "board");
  impl->ball_geom = Id(m, mjOBJ_GEOM, "ball");
  const int jx = Id(m, mjOBJ_JOINT, "tilt_x"), jy = Id(m, mjOBJ_JOINT, "tilt_y");
  const int jb = Id(m, mjOBJ_JOINT, "ball");
  impl->servo_x = Id(m, mjOBJ_ACTUATOR, "servo_x");
  impl->servo_y = Id(m, mjOBJ_ACTUATOR, "servo_y");
  if (impl->ball_body < 0 || impl->board_body < 0 || impl->ball_geom < 0 || jx < 0 || jy < 0 ||
      jb < 0 || impl->servo_x < 0 || impl->servo_y < 0) {
    return Status::Internal("the rig model lacks one of its named parts");
  }
  impl->qpos_x = m->jnt_qposadr[jx];
  impl->qpos_y = m->jnt_qposadr[jy];
  impl->qpos_ball = m->jnt_qposadr[jb];
  impl->dof_ball = m->jnt_dofadr[jb];
  impl->is_wall.assign(m->ngeom, 0);
  for (int g = 0; g < m->ngeom; ++g) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, g);
    if (name != nullptr &&
        (std::strncmp(name, "wall", 4) == 0 || std::strncmp(name, "edge", 4) == 0)) {
      impl->is_wall[g] = 1;
    }
  }
  impl->wall_contact.assign(m->ngeom, 0);
  std::unique_ptr<MazeRig> rig(new MazeRig(std::move(impl)));
  MazeState start;
  start.position = layout.start;
  rig->Reset(start);
  return rig;
}

MazeRig::MazeRig(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MazeRig::~MazeRig() = default;

MazeState MazeRig::Reset(const MazeState& state) {
  Impl& s = *impl_;
  const mjModel* m = s.model.get();
  mjData* d = s.data.get();
  mj_resetData(m, d);
  const double r = s.layout.ball_radius;
  const Eigen::Vector2d p = state.position;
  const Eigen::Vector2d v = state.velocity;
  d->qpos[s.qpos_ball + 0] = p.x();
  d->qpos[s.qpos_ball + 1] = p.y();
  d->qpos[s.qpos_ball + 2] = r;
  d->qpos[s.qpos_ball + 3] = 1;
  d->qpos[s.qpos_ball + 4] = d->qpos[s.qpos_ball + 5] = d->qpos[s.qpos_ball + 6] = 0;
  // Free joint: linear velocity in the world frame, angular in the body's (here the same).
  // Rolling without slip: omega = z x v / r.
  d->qvel[s.dof_ball + 0] = v.x();
  d->qvel[s.dof_ball + 1] = v.y();
  d->qvel[s.dof_ball + 2] = 0;
  d->qvel[s.dof_ball + 3] = -v.y() / r;
  d->qvel[s.dof_ball + 4] = v.x() / r;
  d->qvel[s.dof_ball + 5] = 0;
  s.target = Tilt{};
  s.profile_x = Profile{};
  s.profile_y = Profile{};
  d->ctrl[s.servo_x] = d->ctrl[s.servo_y] = 0;
  mj_forward(m, d);
  std::fill(s.wall_contact.begin(), s.wall_contact.end(), 0);
  s.taken = StepResult{};
  const MazeState now = s.BoardState();
  s.CheckEvents(now);
  return s.camera.Reset(d->time, now.position);
}

StepResult MazeRig::Step(const Eigen::Vector2d& force) {
  Impl& s = *impl_;
  if (s.taken.event != MazeEvent::kNone) {
    StepResult again = s.taken;
    again.wall_hits = 0;
    return again;
  }
  const RigOptions& o = s.options;
  const mjModel* m = s.model.get();
  mjData* d = s.data.get();
  s.target = ForceToTilt(force, o.known_mass, o.physics.gravity, o.conversion, o.max_tilt);
  const double dt = m->opt.timestep;
  StepResult out;
  for (int k = 0; k < o.physics.steps_per_frame; ++k) {
    Impl::Advance(&s.profile_x, s.target.about_x, o.servo_speed, o.servo_acceleration, dt);
    Impl::Advance(&s.profile_y, s.target.about_y, o.servo_speed, o.servo_acceleration, dt);
    d->ctrl[s.servo_x] = s.profile_x.angle;
    d->ctrl[s.servo_y] = s.profile_y.angle;
    mj_step(m, d);
    const MazeState now = s.BoardState();
    if (!now.position.allFinite()) {
      // A broken invariant: the model is built to be stable at its time step.
      std::fprintf(stderr, "MazeRig: the simulation diverged at t = %g s\n", d->time);
      std::abort();
    }
    out.wall_hits += s.NewWallContacts();
    s.camera.Record(d->time, now.position);
    s.CheckEvents(now);
    if (s.taken.event != MazeEvent::kNone) {
      StepResult r = s.taken;
      r.wall_hits = out.wall_hits;
      return r;
    }
  }
  out.state = s.camera.Frame(d->time);
  if (o.compensate_latency) out.state.position += out.state.velocity * o.camera.latency;
  return out;
}

double MazeRig::period() const { return impl_->options.camera.period; }

MazeState MazeRig::true_state() const { return impl_->BoardState(); }

Tilt MazeRig::tilt() const {
  const mjData* d = impl_->data.get();
  return Tilt{d->qpos[impl_->qpos_x], d->qpos[impl_->qpos_y]};
}

Tilt MazeRig::tilt_target() const { return impl_->target; }

double MazeRig::time() const { return impl_->data->time; }

const RigOptions& MazeRig::options() const { return impl_->options; }

const Layout& MazeRig::layout() const { return impl_->layout; }

}  // namespace trajlib::maze::rig
