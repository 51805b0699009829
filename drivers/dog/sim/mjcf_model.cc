// The MJCF text of LittleDog on a heightmap (see mjcf_model.h for the choices).
#include "drivers/dog/sim/mjcf_model.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <locale>
#include <sstream>

namespace trajlib::dog::sim {
namespace {

// Link geometry used only for inertias and collision shapes (the kinematic numbers come from
// model.h). Trunk: a 0.26 x 0.10 x 0.06 m box; hip: a 3 cm cube; upper leg: a 12 mm radius rod
// from the pitch axis to the knee; lower leg: a thin rod from the knee to the foot centre.
constexpr double kTrunkHalf[3] = {0.13, 0.05, 0.03};
constexpr double kHipSide = 0.03;
constexpr double kUpperRadius = 0.012;
constexpr double kCapsuleRadius = 0.008;

std::ostream& V3(std::ostream& o, const Eigen::Vector3d& v) {
  return o << v.x() << ' ' << v.y() << ' ' << v.z();
}

void Inertial(std::ostream& o, const Eigen::Vector3d& pos, double mass, const Eigen::Vector3d& diag,
              const std::string& indent) {
  o << indent << "<inertial pos=\"";
  V3(o, pos) << "\" mass=\"" << mass << "\" diaginertia=\"";
  V3(o, diag) << "\"/>\n";
}

void EmitJoint(std::ostream& o, dog::Leg leg, dog::Joint joint, const ServoParams& servo,
               const std::string& indent) {
  const JointLimit lim = Limit(leg, joint);
  o << indent << "<joint name=\"" << JointElementName(leg, joint) << "\" type=\"hinge\" axis=\"";
  V3(o, JointAxis(joint)) << "\" limited=\"true\" range=\"" << lim.lower << ' ' << lim.upper
                          << "\" damping=\"" << servo.kd << "\" armature=\"" << servo.armature
                          << "\"/>\n";
}

void EmitLeg(std::ostream& o, dog::Leg leg, const ServoParams& servo) {
  const std::string name(LegName(leg));
  // Hip (roll) link.
  o << "      <body name=\"" << name << "_hip\" pos=\"";
  V3(o, HipPosition(leg)) << "\">\n";
  EmitJoint(o, leg, kHipRoll, servo, "        ");
  const double hip_i = kHipMass * kHipSide * kHipSide / 6.0;
  Inertial(o, 0.5 * PitchOffset(leg), kHipMass, Eigen::Vector3d::Constant(hip_i), "        ");
  // Upper leg.
  o << "        <body name=\"" << name << "_upper\" pos=\"";
  V3(o, PitchOffset(leg)) << "\">\n";
  EmitJoint(o, leg, kHipPitch, servo, "          ");
  {
    const double l = kUpperLegLength, r = kUpperRadius, m = kUpperLegMass;
    const double perp = m * (l * l / 12.0 + r * r / 4.0);
    Inertial(o, 0.5 * KneeOffset(leg), m, Eigen::Vector3d(perp, perp, m * r * r / 2.0),
             "          ");
    o << "          <geom name=\"" << name << "_upper\" type=\"capsule\" size=\"" << kCapsuleRadius
      << "\" fromto=\"0 0 " << -0.2 * l << " 0 0 " << -l << "\" class=\"link\"/>\n";
  }
  // Lower leg with the foot.
  o << "          <body name=\"" << name << "_lower\" pos=\"";
  V3(o, KneeOffset(leg)) << "\">\n";
  EmitJoint(o, leg, kKnee, servo, "            ");
  {
    const Eigen::Vector3d foot = FootOffset(leg);
    const double l = foot.norm(), m = kLowerLegMass;
    const double perp = m * l * l / 12.0;
    // The rod lies mostly along z (FootOffset is 15 degrees off it); a diagonal inertia is a
    // fair approximation for a 46 g link.
    Inertial(o, 0.5 * foot, m, Eigen::Vector3d(perp, perp, 0.05 * perp), "            ");
    // The capsule stops short of the ball so that a standing foot touches with the ball only.
    const Eigen::Vector3d end = 0.6 * foot;
    o << "            <geom name=\"" << name << "_lower\" type=\"capsule\" size=\""
      << kCapsuleRadius * 0.8 << "\" fromto=\"0 0 0 ";
    V3(o, end) << "\" class=\"link\"/>\n";
    o << "            <geom name=\"" << FootGeomName(leg) << "\" type=\"sphere\" size=\""
      << kFootRadius << "\" pos=\"";
    V3(o, foot) << "\" class=\"foot\"/>\n";
  }
  o << "          </body>\n        </body>\n      </body>\n";
}

}  // namespace

std::string JointElementName(dog::Leg leg, dog::Joint joint) {
  std::string s(LegName(leg));
  s.append("_");
  s.append(JointName(joint));
  return s;
}

std::string FootGeomName(dog::Leg leg) {
  std::string s(LegName(leg));
  s.append("_foot");
  return s;
}

Heightmap PhysicsTerrain(const Heightmap& terrain, double resolution) {
  if (!(resolution > 0) || terrain.resolution() <= 0) return terrain;
  // Coarser than the whole terrain is the whole terrain's k (a double beyond int is not cast).
  const double cells = std::floor(resolution / terrain.resolution() + 1e-9);
  int k = cells >= std::max(terrain.nx(), terrain.ny()) ? std::max(terrain.nx(), terrain.ny())
                                                        : static_cast<int>(cells);
  while (k > 1 && ((terrain.nx() - 1) % k != 0 || (terrain.ny() - 1) % k != 0)) --k;
  if (k <= 1) return terrain;
  const int nx = (terrain.nx() - 1) / k + 1, ny = (terrain.ny() - 1) / k + 1;
  Heightmap coarse(terrain.x0(), terrain.y0(), k * terrain.resolution(), nx, ny);
  for (int iy = 0; iy < ny; ++iy) {
    for (int ix = 0; ix < nx; ++ix) coarse.at(ix, iy) = terrain.at(k * ix, k * iy);
  }
  return coarse;
}

StatusOr<HfieldLayout> MakeHfield(const Heightmap& terrain, double base) {
  if (Status s = terrain.Validate("terrain"); !s.ok()) return s;
  if (terrain.nx() < 2 || terrain.ny() < 2) {
    return Status::InvalidArgument("terrain: a MuJoCo hfield needs at least 2 x 2 nodes");
  }
  if (!(base > 0) || !std::isfinite(base)) {
    return Status::InvalidArgument("hfield base must be finite and > 0");
  }
  HfieldLayout h;
  h.nrow = terrain.ny();
  h.ncol = terrain.nx();
  const double lo = terrain.MinHeight(), hi = terrain.MaxHeight();
  const double elevation = hi - lo > 1e-6 ? hi - lo : 1e-3;
  h.size = Eigen::Vector4d(terrain.size_x() / 2, terrain.size_y() / 2, elevation, base);
  h.pos =
      Eigen::Vector3d(terrain.x0() + terrain.size_x() / 2, terrain.y0() + terrain.size_y() / 2, lo);
  h.data.resize(terrain.heights().size());
  // Heightmap and hfield share the layout: index iy * nx + ix in both.
  for (std::size_t i = 0; i < h.data.size(); ++i) {
    const double v = (terrain.heights()[i] - lo) / elevation;
    h.data[i] = static_cast<float>(std::clamp(v, 0.0, 1.0));
  }
  return h;
}

StatusOr<std::string> BuildMjcf(const Heightmap& terrain, const MjcfOptions& options) {
  StatusOr<HfieldLayout> hf = MakeHfield(terrain, options.hfield_base);
  if (!hf.ok()) return hf.status();
  const ServoParams& sv = options.servo;
  const ContactParams& ct = options.contact;
  if (!(options.timestep > 0) || !(sv.kp > 0) || !(sv.kd >= 0) || !(sv.armature >= 0) ||
      !(sv.torque_limit > 0) || !(ct.foot_friction > 0) || !(ct.body_friction >= 0) ||
      !(ct.solref_timeconst > 0) || !(ct.impratio > 0) || ct.noslip_iterations < 0 ||
      !(ct.solref_dampratio > 0)) {
    return Status::InvalidArgument(
        "MJCF options: timestep, gains, limits and contact parameters "
        "must be positive");
  }
  if (!(options.hfield_resolution >= 0) || !std::isfinite(options.hfield_resolution)) {
    return Status::InvalidArgument("MJCF options: hfield_resolution must be finite and >= 0");
  }

  std::ostringstream o;
  o.imbue(std::locale::classic());
  o << std::setprecision(10);
  o << "<mujoco model=\"littledog\">\n"
    << "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "  <option timestep=\"" << options.timestep
    << "\" gravity=\"0 0 -9.81\" integrator=\"Euler\" cone=\"elliptic\" impratio=\"" << ct.impratio
    << "\" noslip_iterations=\"" << ct.noslip_iterations
    << "\"/>\n"
    // Ball feet on a heightfield make several contacts each (one per nearby prism), and a
    // full constraint buffer silently drops contacts (MuJoCo 2.2 logs it to MUJOCO_LOG.TXT), so
    // njmax is generous. The stack: MuJoCo 2.2's default, 5 * njmax^2 numbers, is cleared by
    // every mj_makeData; the solver needs about 2 nv numbers per constraint row, so 150k holds
    // njmax rows with room to spare (sizes measured on seeded rocks courses; see
    // tests/experiments/RESULTS.md).
    << "  <size njmax=\"2000\" nconmax=\"500\" nstack=\"150000\"/>\n"
    << "  <default>\n"
    << "    <geom contype=\"1\" conaffinity=\"0\" condim=\"3\" solref=\"" << ct.solref_timeconst
    << ' ' << ct.solref_dampratio << "\"/>\n"
    << "    <default class=\"link\"><geom friction=\"" << ct.body_friction
    << " 0 0\" rgba=\"0.6 0.6 0.65 1\"/></default>\n"
    << "    <default class=\"foot\"><geom friction=\"" << ct.foot_friction
    << " 0 0\" priority=\"1\" rgba=\"0.1 0.1 0.1 1\"/></default>\n"
    << "  </default>\n";
  const HfieldLayout& h = *hf;
  o << "  <asset>\n    <hfield name=\"terrain\" nrow=\"" << h.nrow << "\" ncol=\"" << h.ncol
    << "\" size=\"" << h.size(0) << ' ' << h.size(1) << ' ' << h.size(2) << ' ' << h.size(3)
    << "\"/>\n  </asset>\n";
  o << "  <worldbody>\n"
    << "    <geom name=\"terrain\" type=\"hfield\" hfield=\"terrain\" pos=\"";
  V3(o, h.pos) << "\" contype=\"0\" conaffinity=\"1\" friction=\"" << ct.body_friction
               << " 0 0\" rgba=\"0.55 0.5 0.45 1\"/>\n";
  o << "    <geom name=\"floor\" type=\"plane\" size=\"0 0 1\" pos=\"0 0 " << h.pos.z() - 0.001
    << "\" contype=\"0\" conaffinity=\"1\" friction=\"" << ct.body_friction << " 0 0\"/>\n";
  o << "    <body name=\"trunk\" pos=\"" << h.pos.x() << ' ' << h.pos.y() << ' '
    << h.pos.z() + h.size(2) + kHomeTrunkHeight << "\">\n"
    << "      <freejoint name=\"root\"/>\n";
  {
    const double m = kTrunkMass, a = 2 * kTrunkHalf[0], b = 2 * kTrunkHalf[1],
                 c = 2 * kTrunkHalf[2];
    Inertial(o, Eigen::Vector3d::Zero(), m,
             Eigen::Vector3d(m * (b * b + c * c) / 12, m * (a * a + c * c) / 12,
                             m * (a * a + b * b) / 12),
             "      ");
    o << "      <geom name=\"trunk\" type=\"box\" size=\"" << kTrunkHalf[0] << ' ' << kTrunkHalf[1]
      << ' ' << kTrunkHalf[2] << "\" class=\"link\" rgba=\"0.8 0.7 0.2 1\"/>\n";
  }
  for (dog::Leg leg : kAllLegs) EmitLeg(o, leg, sv);
  o << "    </body>\n  </worldbody>\n  <actuator>\n";
  for (dog::Leg leg : kAllLegs) {
    for (dog::Joint j : {kHipRoll, kHipPitch, kKnee}) {
      const JointLimit lim = Limit(leg, j);
      const std::string n = JointElementName(leg, j);
      o << "    <position name=\"" << n << "\" joint=\"" << n << "\" kp=\"" << sv.kp
        << "\" ctrllimited=\"true\" ctrlrange=\"" << lim.lower << ' ' << lim.upper
        << "\" forcelimited=\"true\" forcerange=\"" << -sv.torque_limit << ' ' << sv.torque_limit
        << "\"/>\n";
    }
  }
  o << "  </actuator>\n</mujoco>\n";
  return o.str();
}

}  // namespace trajlib::dog::sim
