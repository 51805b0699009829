// The MJCF of the maze rig.
#include "drivers/maze/rig/rig_model.h"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace trajlib::maze::rig {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Inertia of the servo gear train reflected onto each tilt axis (kg m^2); it dwarfs the board's
// and makes the servo loop independent of the layout.
constexpr double kArmature = 0.01;
constexpr double kSurfaceThickness = 0.005;
constexpr double kEdgeThickness = 0.01;
constexpr double kEdgeHeight = 0.025;  // twice the marble: it cannot jump the frame
// The surface reaches under the frame so that the marble never meets its border.
constexpr double kSurfaceOverhang = 0.01;

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

Status ValidateRigPhysics(const RigPhysics& p) {
  auto message = [](const char* name, const char* what) {
    std::string m = "rig ";
    m.append(name).append(what);
    return m;
  };
  auto positive = [&](double v, const char* name) {
    return Finite(v) && v > 0
               ? Status::Ok()
               : Status::InvalidArgument(message(name, " must be positive and finite"));
  };
  auto non_negative = [&](double v, const char* name) {
    return Finite(v) && v >= 0
               ? Status::Ok()
               : Status::InvalidArgument(message(name, " must be finite and not negative"));
  };
  TRAJLIB_RETURN_IF_ERROR(positive(p.ball_mass, "ball_mass"));
  TRAJLIB_RETURN_IF_ERROR(positive(p.gravity, "gravity"));
  TRAJLIB_RETURN_IF_ERROR(non_negative(p.rolling_resistance, "rolling_resistance"));
  TRAJLIB_RETURN_IF_ERROR(non_negative(p.sliding_friction, "sliding_friction"));
  TRAJLIB_RETURN_IF_ERROR(non_negative(p.wall_friction, "wall_friction"));
  TRAJLIB_RETURN_IF_ERROR(positive(p.contact_timeconst, "contact_timeconst"));
  TRAJLIB_RETURN_IF_ERROR(positive(p.wall_damping_ratio, "wall_damping_ratio"));
  TRAJLIB_RETURN_IF_ERROR(positive(p.servo_frequency, "servo_frequency"));
  TRAJLIB_RETURN_IF_ERROR(positive(p.servo_damping_ratio, "servo_damping_ratio"));
  TRAJLIB_RETURN_IF_ERROR(positive(p.board_mass, "board_mass"));
  if (p.steps_per_frame < 1) {
    return Status::InvalidArgument("rig steps_per_frame must be at least 1");
  }
  return Status::Ok();
}

StatusOr<std::string> RigMjcf(const Layout& layout, const RigPhysics& p, double timestep) {
  TRAJLIB_RETURN_IF_ERROR(ValidateRigPhysics(p));
  if (!(layout.ball_radius > 0) || !Finite(layout.ball_radius)) {
    return Status::InvalidArgument("layout ball_radius must be positive");
  }
  if (!(layout.width > 0) || !(layout.height > 0)) {
    return Status::InvalidArgument("layout width and height must be positive");
  }
  if (!(timestep > 0) || !Finite(timestep)) {
    return Status::InvalidArgument("rig timestep must be positive");
  }
  const double r = layout.ball_radius;
  const double cx = layout.width / 2, cy = layout.height / 2;
  const double w = cx + kSurfaceOverhang, h = cy + kSurfaceOverhang;
  // The servo loop on the reflected inertia plus the board's own.
  const double board_inertia =
      p.board_mass * (4 * std::max(w, h) * std::max(w, h) + kSurfaceThickness * kSurfaceThickness) /
      12;
  const double inertia = kArmature + board_inertia;
  const double omega = 2 * kPi * p.servo_frequency;
  const double kp = inertia * omega * omega;
  const double kv = 2 * p.servo_damping_ratio * omega * inertia;

  std::ostringstream x;
  x << std::setprecision(12);
  x << "<mujoco model=\"trajlib-maze-rig\">\n"
    << "  <compiler angle=\"radian\"/>\n"
    << "  <option timestep=\"" << timestep << "\" gravity=\"0 0 " << -p.gravity
    << "\" cone=\"elliptic\" integrator=\"Euler\"/>\n"
    << "  <default><geom contype=\"0\" conaffinity=\"0\"/></default>\n"
    << "  <worldbody>\n"
    << "    <body name=\"gimbal\" pos=\"" << cx << " " << cy << " 0\">\n"
    << "      <inertial pos=\"0 0 0\" mass=\"0.05\" diaginertia=\"1e-4 1e-4 1e-4\"/>\n"
    << "      <joint name=\"tilt_x\" type=\"hinge\" axis=\"1 0 0\" armature=\"" << kArmature
    << "\" damping=\"" << kv << "\"/>\n"
    << "      <body name=\"board\" pos=\"0 0 0\">\n"
    << "        <joint name=\"tilt_y\" type=\"hinge\" axis=\"0 1 0\" armature=\"" << kArmature
    << "\" damping=\"" << kv << "\"/>\n"
    << "        <geom name=\"surface\" type=\"box\" pos=\"0 0 " << -kSurfaceThickness / 2
    << "\" size=\"" << w << " " << h << " " << kSurfaceThickness / 2 << "\" mass=\"" << p.board_mass
    << "\"/>\n";
  // Walls: capsule axes at the marble's centre height, so the contact distance in the plane is
  // ball_radius + wall_radius as in the simulator.
  const double wr = std::max(layout.wall_radius, 1e-4);
  for (size_t i = 0; i < layout.walls.size(); ++i) {
    const Wall& wall = layout.walls[i];
    const Eigen::Vector2d a = wall.a - Eigen::Vector2d(cx, cy);
    const Eigen::Vector2d b = wall.b - Eigen::Vector2d(cx, cy);
    x << "        <geom name=\"wall" << i << "\" mass=\"1e-4\" ";
    if ((b - a).norm() < 1e-9) {
      x << "type=\"sphere\" size=\"" << wr << "\" pos=\"" << a.x() << " " << a.y() << " " << r
        << "\"/>\n";
    } else {
      x << "type=\"capsule\" size=\"" << wr << "\" fromto=\"" << a.x() << " " << a.y() << " " << r
        << " " << b.x() << " " << b.y() << " " << r << "\"/>\n";
    }
  }
  // Edges: boxes outside the board whose inner faces are its border.
  const double t = kEdgeThickness / 2, zh = kEdgeHeight / 2;
  const double edges[4][6] = {
      {-cx - t, 0, zh, t, cy + 2 * t, zh},  // left
      {cx + t, 0, zh, t, cy + 2 * t, zh},   // right
      {0, -cy - t, zh, cx + 2 * t, t, zh},  // bottom
      {0, cy + t, zh, cx + 2 * t, t, zh},   // top
  };
  for (int i = 0; i < 4; ++i) {
    x << "        <geom name=\"edge" << i << "\" type=\"box\" mass=\"1e-4\" pos=\"" << edges[i][0]
      << " " << edges[i][1] << " " << edges[i][2] << "\" size=\"" << edges[i][3] << " "
      << edges[i][4] << " " << edges[i][5] << "\"/>\n";
  }
  x << "      </body>\n"
    << "    </body>\n"
    << "    <body name=\"ball\" pos=\"" << layout.start.x() << " " << layout.start.y() << " " << r
    << "\">\n"
    << "      <freejoint name=\"ball\"/>\n"
    << "      <geom name=\"ball\" type=\"sphere\" size=\"" << r << "\" mass=\"" << p.ball_mass
    << "\"/>\n"
    << "    </body>\n"
    << "  </worldbody>\n"
    << "  <contact>\n"
    << "    <pair geom1=\"ball\" geom2=\"surface\" condim=\"" << (p.rolling_resistance > 0 ? 6 : 3)
    << "\" friction=\"" << p.sliding_friction << " " << p.sliding_friction << " " << 1e-4 * r << " "
    << p.rolling_resistance * r << " " << p.rolling_resistance * r << "\" solref=\""
    << p.contact_timeconst << " 1\"/>\n";
  auto wall_pair = [&](const char* kind, size_t i) {
    std::string name = kind;
    name.append(std::to_string(i));
    x << "    <pair geom1=\"ball\" geom2=\"" << name << "\" condim=\"3\" friction=\""
      << p.wall_friction << " " << p.wall_friction << " 0 0 0\" solref=\"" << p.contact_timeconst
      << " " << p.wall_damping_ratio << "\"/>\n";
  };
  for (size_t i = 0; i < layout.walls.size(); ++i) wall_pair("wall", i);
  for (size_t i = 0; i < 4; ++i) wall_pair("edge", i);
  x << "  </contact>\n"
    << "  <actuator>\n"
    << "    <position name=\"servo_x\" joint=\"tilt_x\" kp=\"" << kp << "\"/>\n"
    << "    <position name=\"servo_y\" joint=\"tilt_y\" kp=\"" << kp << "\"/>\n"
    << "  </actuator>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace trajlib::maze::rig
