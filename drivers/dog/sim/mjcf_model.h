// The MuJoCo (MJCF) model of LittleDog on a trajlib heightmap, built from drivers/dog/model.h.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "drivers/dog/heightmap.h"
#include "drivers/dog/model.h"
#include "idl/status.h"

namespace trajlib::dog::sim {

/// The joint servos: one MuJoCo position actuator (the P term) per joint plus joint damping
/// (the D term on the joint velocity, which MuJoCo's Euler integrator treats implicitly, so the
/// servo stays stable at any gain). Both act every physics step, i.e. at 500 Hz with the
/// default timestep, like LittleDog's on-board PD loop (thesis 1.2.2).
///
/// The defaults are chosen, not measured: the standing load at home is about 0.2–0.25 N·m per
/// joint, so kp = 25 N·m/rad leaves ~0.01 rad of servo error (≈ 0.5 mm of trunk sag); kd = 0.3
/// N·m·s/rad damps the loaded hip joints about critically (a ~12 ms response, within one 10 ms
/// command period). Softer servos (kp = 12) let a crawling body overshoot its targets and tip
/// over the support triangle's edge at body speeds of 0.1 m/s. The armature stands for the
/// geared motor's reflected rotor inertia and the torque limit for a small geared servo.
struct ServoParams {
  double kp = 25.0;           ///< N·m/rad
  double kd = 0.3;            ///< N·m·s/rad
  double armature = 2e-4;     ///< kg·m², added to every leg joint
  double torque_limit = 3.5;  ///< N·m, symmetric
};

/// Contact model. Ball feet on rock or painted plywood: a hard rubber-like ball on a rough
/// surface has a Coulomb coefficient of roughly 0.8–1.0, so friction = 0.9 (the thesis reports
/// foot slip as an occasional disturbance, not the rule, so the coefficient is high). condim 3
/// (sliding friction only): a ball touching at a point has no useful torsional friction, and
/// no rolling friction because the feet really roll (appendix A.1). The elliptic cone gives the
/// exact Coulomb cone, so slip sets in where it should. solref timeconst 5 ms (≥ 2 × timestep,
/// MuJoCo's stability bound) keeps the penetration under a standing dog well below 1 mm.
struct ContactParams {
  double foot_friction = 0.9;       ///< feet against the terrain (the feet have contact priority)
  double body_friction = 0.6;       ///< trunk and leg links against the terrain
  double solref_timeconst = 0.005;  ///< s
  double solref_dampratio = 1.0;
  /// Friction-to-normal impedance ratio. MuJoCo's friction is a soft constraint: under a steady
  /// tangential load (the splayed legs push their feet outwards) a standing foot creeps, ~1 mm/s
  /// with the defaults. The no-slip post-solver below removes that creep; a high impratio (10)
  /// reduces it too but halves the simulation speed, so it stays at MuJoCo's default.
  double impratio = 1.0;
  /// Iterations of MuJoCo's no-slip post-solver (0 switches it off).
  int noslip_iterations = 3;
};

struct MjcfOptions {
  double timestep = 0.002;  ///< s; 500 Hz, the servo rate
  ServoParams servo;
  ContactParams contact;
  /// Depth of the hfield's solid base below its lowest point (m); MuJoCo needs it > 0.
  double hfield_base = 0.05;
  /// Node spacing (m) of the heightfield MuJoCo collides with (see PhysicsTerrain): a finer
  /// terrain is sampled at every k-th node. MuJoCo tests each heightfield prism under a foot or
  /// link with libccd, which dominated the stepping on rocks: 1 cm steps faster than 5 mm at
  /// the same crossings (chosen by exp-dog-rocks; see tests/experiments/RESULTS.md). The
  /// ball foot's diameter is 2 cm, so 1 cm still resolves what it stands on. 0: the terrain's
  /// own spacing.
  double hfield_resolution = 0.01;
};

/// The heightmap the physics uses for `terrain` (DogWorld: the planner and the executor keep
/// the terrain itself): every k-th node, k the largest integer with k · terrain.resolution() <=
/// `resolution` that divides both nx − 1 and ny − 1, so that the grid keeps its extent and its
/// nodes are terrain nodes. `terrain` itself when k is 1 (resolution <= 0, or the terrain at least
/// that coarse).
Heightmap PhysicsTerrain(const Heightmap& terrain, double resolution);

/// How a Heightmap lands in a MuJoCo hfield. Heightmap node (ix, iy) is hfield row iy, column
/// ix (MuJoCo rows run along +y, columns along +x, data row-major, exactly the Heightmap's
/// layout), so data[iy * nx + ix] = (h(ix, iy) − min) / elevation, each in [0, 1]. The hfield
/// geom sits at pos = (centre x, centre y, min) with size = (size_x / 2, size_y / 2,
/// elevation, base); MuJoCo's surface at a node is then pos.z + elevation · data = h.
/// elevation = max − min, or 1e-3 m for a flat map (MuJoCo needs a positive size; the data are
/// then all 0).
struct HfieldLayout {
  int nrow = 0;                                    ///< = heightmap.ny()
  int ncol = 0;                                    ///< = heightmap.nx()
  Eigen::Vector4d size = Eigen::Vector4d::Zero();  ///< (rx, ry, elevation, base)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();   ///< geom position in the world
  std::vector<float> data;                         ///< nrow * ncol values in [0, 1]
};

/// The hfield for `terrain`. Errors: kInvalidArgument when terrain.Validate() fails, when it
/// has fewer than 2 nodes along x or y, or when base <= 0.
StatusOr<HfieldLayout> MakeHfield(const Heightmap& terrain, double base);

/// Names of the model's elements (the world looks them up by name): joint and actuator
/// "FL_hip_roll", ..., "HR_knee"; foot geoms "FL_foot", ...; the trunk body "trunk" with its
/// free joint "root"; the terrain geom "terrain" and hfield asset "terrain".
std::string JointElementName(Leg leg, Joint joint);
std::string FootGeomName(Leg leg);

/// The MJCF text of LittleDog standing over `terrain`: a free-floating trunk (box, 1.8 kg) and
/// four legs (hip, upper, lower leg with masses and axes from model.h; the foot a sphere of
/// kFootRadius at FootOffset), so MuJoCo's foot centres equal kinematics.h's FootPosition for
/// the same angles; 12 position servos; the terrain hfield plus a floor plane 1 mm below the
/// terrain's lowest point, so a dog walking off the map lands somewhere. Only terrain contacts
/// are generated (no self-collision). MuJoCo 2.2.2's MJCF cannot carry hfield elevation data:
/// after loading, copy MakeHfield(...).data into mjModel::hfield_data (DogWorld does).
/// Errors: those of MakeHfield; kInvalidArgument for a non-positive timestep or gains.
StatusOr<std::string> BuildMjcf(const Heightmap& terrain, const MjcfOptions& options = {});

}  // namespace trajlib::dog::sim
