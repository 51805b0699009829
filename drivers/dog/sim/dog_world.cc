// The MuJoCo LittleDog world (see dog_world.h).
#include "drivers/dog/sim/dog_world.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <utility>

namespace trajlib::dog::sim {
namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};

constexpr double kContactForceThreshold = 0.1;  // N
constexpr double kFallCosTilt = 0.5;            // cos 60 degrees

// MuJoCo's warnings (an unstable simulation, a full contact buffer) go to the program's standard
// error with its other diagnostics, not to a MUJOCO_LOG.TXT in the working directory.
void WarnToStderr(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

// mj_loadXML keeps global parser state in MuJoCo 2.2.2: one load at a time.
std::mutex& LoadMutex() {
  static std::mutex m;
  return m;
}

StatusOr<mjModel*> LoadFromString(const std::string& xml) {
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const char* kName = "littledog.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), kName, static_cast<int>(xml.size())) != 0) {
    return Status::Internal("mj_makeEmptyFileVFS failed");
  }
  const int idx = mj_findFileVFS(vfs.get(), kName);
  if (idx < 0) return Status::Internal("mj_findFileVFS failed");
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* m = nullptr;
  {
    std::lock_guard<std::mutex> lock(LoadMutex());
    mju_user_warning = WarnToStderr;
    m = mj_loadXML(kName, vfs.get(), error, sizeof(error));
  }
  if (m == nullptr) {
    std::string msg("MuJoCo rejected the LittleDog model: ");
    msg.append(error);
    return Status::Internal(std::move(msg));
  }
  return m;
}

int Id(const mjModel* m, int type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    std::string msg("LittleDog model lacks element ");
    msg.append(name);
    AbortOnBadStatusOrAccess(Status::Internal(std::move(msg)));
  }
  return id;
}

Eigen::Quaterniond SmallRotation(std::mt19937_64& rng, double stddev) {
  std::normal_distribution<double> n(0.0, stddev);
  const Eigen::Vector3d v(n(rng), n(rng), n(rng));
  const double a = v.norm();
  if (a < 1e-15) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, v / a));
}

}  // namespace

struct DogWorld::Impl {
  Heightmap terrain;
  WorldOptions options;
  std::string mjcf;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;

  int trunk_body = -1, trunk_geom = -1, terrain_geom = -1, floor_geom = -1;
  int root_qpos = 0, root_qvel = 0;
  std::array<int, kNumJoints> joint_qpos{}, joint_dof{}, actuator{};
  std::array<int, kNumLegs> foot_geom{}, lower_body{};
  std::array<double, kNumLegs> foot_friction{};
  Vector12d lower = Vector12d::Zero(), upper = Vector12d::Zero();

  Vector12d desired = HomeJointAngles();
  std::mt19937_64 rng;
  TrunkState mocap;
  double time = 0;
  bool fallen = false;
  int slip_events = 0;
  struct Slip {
    bool active = false;
    double end = 0;
    bool push = false;
    Eigen::Vector3d force = Eigen::Vector3d::Zero();
  };
  std::array<Slip, kNumLegs> slips;

  double period() const { return options.physics_steps_per_command * model->opt.timestep; }

  bool IsGround(int geom) const { return geom == terrain_geom || geom == floor_geom; }

  Eigen::Isometry3d TruePose() const {
    const mjtNum* q = data->qpos + root_qpos;
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Eigen::Vector3d(q[0], q[1], q[2]);
    t.linear() = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).normalized().toRotationMatrix();
    return t;
  }

  Eigen::Isometry3d SampleMocap() {
    Eigen::Isometry3d p = TruePose();
    const Disturbances& dist = options.disturbances;
    if (dist.mocap_noise) {
      std::normal_distribution<double> n(0.0, dist.mocap_position_stddev);
      p.translation() += Eigen::Vector3d(n(rng), n(rng), n(rng));
      p.linear() = SmallRotation(rng, dist.mocap_angle_stddev).toRotationMatrix() * p.linear();
    }
    return p;
  }

  void UpdateMocap(bool first) {
    const Eigen::Isometry3d now = SampleMocap();
    if (first) {
      mocap.linear_velocity.setZero();
      mocap.angular_velocity.setZero();
    } else {
      const double dt = period();
      mocap.linear_velocity = (now.translation() - mocap.pose.translation()) / dt;
      const Eigen::AngleAxisd d(now.linear() * mocap.pose.linear().transpose());
      mocap.angular_velocity = d.axis() * (d.angle() / dt);
    }
    mocap.pose = now;
  }

  void StartSlips() {
    const Disturbances& dist = options.disturbances;
    const double dt = period();
    for (Leg leg : kAllLegs) {
      Slip& s = slips[leg];
      if (s.active && time >= s.end) {
        s.active = false;
        model->geom_friction[3 * foot_geom[leg]] = foot_friction[leg];
      }
    }
    if (!dist.foot_slip) return;
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // Draw every period, so the random stream does not depend on the contacts.
    const double event = u(rng), which = u(rng), kind = u(rng), amount = u(rng), dir = u(rng);
    if (event >= 1.0 - std::exp(-dist.slip_rate * dt)) return;
    const std::array<bool, kNumLegs> contacts = Contacts();
    std::array<Leg, kNumLegs> candidates{};
    int n = 0;
    for (Leg leg : kAllLegs) {
      if (contacts[leg] && !slips[leg].active) candidates[n++] = leg;
    }
    if (n == 0) return;
    const Leg leg = candidates[std::min(n - 1, static_cast<int>(which * n))];
    Slip& s = slips[leg];
    s.active = true;
    s.end = time + dist.slip_duration;
    s.push = kind < dist.slip_push_probability;
    if (s.push) {
      const double a = 2 * M_PI * dir;
      s.force = dist.slip_push_force * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    } else {
      const double scale =
          dist.slip_friction_min + amount * (dist.slip_friction_max - dist.slip_friction_min);
      model->geom_friction[3 * foot_geom[leg]] = foot_friction[leg] * scale;
    }
    ++slip_events;
  }

  void ApplyPushes() {
    for (Leg leg : kAllLegs) {
      mjtNum* f = data->xfrc_applied + 6 * lower_body[leg];
      std::fill(f, f + 6, 0.0);
      const Slip& s = slips[leg];
      if (!s.active || !s.push) continue;
      // xfrc_applied acts at the body's centre of mass: add the moment of a force at the foot.
      const Eigen::Map<const Eigen::Vector3d> foot(data->geom_xpos + 3 * foot_geom[leg]);
      const Eigen::Map<const Eigen::Vector3d> com(data->xipos + 3 * lower_body[leg]);
      const Eigen::Vector3d torque = (foot - com).cross(s.force);
      for (int i = 0; i < 3; ++i) {
        f[i] = s.force[i];
        f[3 + i] = torque[i];
      }
    }
  }

  std::array<bool, kNumLegs> Contacts() const {
    std::array<bool, kNumLegs> c{};
    for (int i = 0; i < data->ncon; ++i) {
      const mjContact& con = data->contact[i];
      for (Leg leg : kAllLegs) {
        const int g = foot_geom[leg];
        if ((con.geom1 == g && IsGround(con.geom2)) || (con.geom2 == g && IsGround(con.geom1))) {
          mjtNum f[6];
          mj_contactForce(model.get(), data.get(), i, f);
          if (f[0] > kContactForceThreshold) c[leg] = true;
        }
      }
    }
    return c;
  }

  void CheckFall() {
    if (fallen) return;
    for (int i = 0; i < data->ncon; ++i) {
      const mjContact& con = data->contact[i];
      if ((con.geom1 == trunk_geom && IsGround(con.geom2)) ||
          (con.geom2 == trunk_geom && IsGround(con.geom1))) {
        fallen = true;
        return;
      }
    }
    if (TruePose().linear()(2, 2) < kFallCosTilt) fallen = true;
  }
};

DogWorld::DogWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DogWorld::DogWorld(DogWorld&&) noexcept = default;
DogWorld& DogWorld::operator=(DogWorld&&) noexcept = default;
DogWorld::~DogWorld() = default;

StatusOr<DogWorld> DogWorld::Create(const Heightmap& terrain, const WorldOptions& options) {
  if (options.physics_steps_per_command < 1) {
    return Status::InvalidArgument("physics_steps_per_command must be >= 1");
  }
  // MuJoCo collides with a heightfield of at most options.model.hfield_resolution spacing; the
  // world's terrain() stays the map it was given.
  if (Status s = terrain.Validate("terrain"); !s.ok()) return s;
  const Heightmap physics = PhysicsTerrain(terrain, options.model.hfield_resolution);
  StatusOr<HfieldLayout> hf = MakeHfield(physics, options.model.hfield_base);
  if (!hf.ok()) return hf.status();
  StatusOr<std::string> xml = BuildMjcf(physics, options.model);
  if (!xml.ok()) return xml.status();
  StatusOr<mjModel*> loaded = LoadFromString(*xml);
  if (!loaded.ok()) return loaded.status();

  auto impl = std::make_unique<Impl>();
  impl->terrain = terrain;
  impl->options = options;
  impl->mjcf = std::move(xml).value();
  impl->model.reset(*loaded);
  mjModel* m = impl->model.get();

  const int hfield = Id(m, mjOBJ_HFIELD, "terrain");
  const int adr = m->hfield_adr[hfield];
  if (m->hfield_nrow[hfield] * m->hfield_ncol[hfield] != static_cast<int>(hf->data.size())) {
    return Status::Internal("hfield size mismatch after loading the model");
  }
  std::copy(hf->data.begin(), hf->data.end(), m->hfield_data + adr);

  impl->data.reset(mj_makeData(m));
  if (impl->data == nullptr) return Status::Internal("mj_makeData failed");
  impl->trunk_body = Id(m, mjOBJ_BODY, "trunk");
  impl->trunk_geom = Id(m, mjOBJ_GEOM, "trunk");
  impl->terrain_geom = Id(m, mjOBJ_GEOM, "terrain");
  impl->floor_geom = Id(m, mjOBJ_GEOM, "floor");
  const int root = Id(m, mjOBJ_JOINT, "root");
  impl->root_qpos = m->jnt_qposadr[root];
  impl->root_qvel = m->jnt_dofadr[root];
  for (Leg leg : kAllLegs) {
    for (Joint j : {kHipRoll, kHipPitch, kKnee}) {
      const int k = JointIndex(leg, j);
      const std::string name = JointElementName(leg, j);
      const int jid = Id(m, mjOBJ_JOINT, name);
      impl->joint_qpos[k] = m->jnt_qposadr[jid];
      impl->joint_dof[k] = m->jnt_dofadr[jid];
      impl->actuator[k] = Id(m, mjOBJ_ACTUATOR, name);
      impl->lower[k] = Limit(leg, j).lower;
      impl->upper[k] = Limit(leg, j).upper;
    }
    impl->foot_geom[leg] = Id(m, mjOBJ_GEOM, FootGeomName(leg));
    std::string lower_name(LegName(leg));
    lower_name.append("_lower");
    impl->lower_body[leg] = Id(m, mjOBJ_BODY, lower_name);
    impl->foot_friction[leg] = m->geom_friction[3 * impl->foot_geom[leg]];
  }
  DogWorld world(std::move(impl));
  world.Reset(terrain.x0() + terrain.size_x() / 2, terrain.y0() + terrain.size_y() / 2, 0.0);
  return world;
}

void DogWorld::Reset(double x, double y, double yaw) {
  Impl& w = *impl_;
  mjModel* m = w.model.get();
  mjData* d = w.data.get();
  mj_resetData(m, d);
  for (Leg leg : kAllLegs) {
    m->geom_friction[3 * w.foot_geom[leg]] = w.foot_friction[leg];
    w.slips[leg] = Impl::Slip{};
  }
  mjtNum* q = d->qpos + w.root_qpos;
  q[0] = x;
  q[1] = y;
  q[2] = 0;
  q[3] = std::cos(yaw / 2);
  q[4] = 0;
  q[5] = 0;
  q[6] = std::sin(yaw / 2);
  const Vector12d home = HomeJointAngles();
  for (int k = 0; k < kNumJoints; ++k) {
    d->qpos[w.joint_qpos[k]] = home[k];
    d->ctrl[w.actuator[k]] = home[k];
  }
  // Raise the trunk until the highest foot rests on the terrain.
  mj_kinematics(m, d);
  double z = -1e9;
  for (Leg leg : kAllLegs) {
    const mjtNum* f = d->geom_xpos + 3 * w.foot_geom[leg];
    z = std::max(z, w.terrain.Height(f[0], f[1]) + kFootRadius - f[2]);
  }
  q[2] = z;
  mj_forward(m, d);
  w.desired = home;
  w.time = 0;
  w.fallen = false;
  w.slip_events = 0;
  w.rng.seed(w.options.seed);
  w.UpdateMocap(true);
}

void DogWorld::SetDesiredJoints(const Vector12d& q) {
  Impl& w = *impl_;
  for (int k = 0; k < kNumJoints; ++k) {
    if (std::isfinite(q[k])) w.desired[k] = std::clamp(q[k], w.lower[k], w.upper[k]);
  }
}

const Vector12d& DogWorld::desired_joints() const { return impl_->desired; }

void DogWorld::Step() {
  Impl& w = *impl_;
  mjModel* m = w.model.get();
  mjData* d = w.data.get();
  const Disturbances& dist = w.options.disturbances;
  std::normal_distribution<double> noise(0.0, dist.servo_noise_stddev);
  for (int k = 0; k < kNumJoints; ++k) {
    double c = w.desired[k];
    if (dist.servo_noise) c = std::clamp(c + noise(w.rng), w.lower[k], w.upper[k]);
    d->ctrl[w.actuator[k]] = c;
  }
  w.StartSlips();
  for (int i = 0; i < w.options.physics_steps_per_command; ++i) {
    w.ApplyPushes();
    mj_step(m, d);
    w.CheckFall();
  }
  w.time += w.period();
  w.UpdateMocap(false);
}

double DogWorld::time() const { return impl_->time; }
double DogWorld::command_period() const { return impl_->period(); }
const TrunkState& DogWorld::Trunk() const { return impl_->mocap; }

TrunkState DogWorld::TrueTrunk() const {
  const Impl& w = *impl_;
  TrunkState s;
  s.pose = w.TruePose();
  const mjtNum* v = w.data->qvel + w.root_qvel;
  s.linear_velocity = Eigen::Vector3d(v[0], v[1], v[2]);
  // MuJoCo's free-joint angular velocity is in the body frame.
  s.angular_velocity = s.pose.linear() * Eigen::Vector3d(v[3], v[4], v[5]);
  return s;
}

Vector12d DogWorld::JointAngles() const {
  Vector12d q;
  for (int k = 0; k < kNumJoints; ++k) q[k] = impl_->data->qpos[impl_->joint_qpos[k]];
  return q;
}

Vector12d DogWorld::JointVelocities() const {
  Vector12d v;
  for (int k = 0; k < kNumJoints; ++k) v[k] = impl_->data->qvel[impl_->joint_dof[k]];
  return v;
}

std::array<bool, kNumLegs> DogWorld::FootContacts() const { return impl_->Contacts(); }

Vector12d DogWorld::FootPositions() const {
  Vector12d p;
  for (Leg leg : kAllLegs) {
    const mjtNum* f = impl_->data->geom_xpos + 3 * impl_->foot_geom[leg];
    p.segment<3>(3 * leg) = Eigen::Vector3d(f[0], f[1], f[2]);
  }
  return p;
}

bool DogWorld::fallen() const { return impl_->fallen; }
int DogWorld::slip_events() const { return impl_->slip_events; }
const Heightmap& DogWorld::terrain() const { return impl_->terrain; }
const WorldOptions& DogWorld::options() const { return impl_->options; }
const std::string& DogWorld::mjcf() const { return impl_->mjcf; }

}  // namespace trajlib::dog::sim
