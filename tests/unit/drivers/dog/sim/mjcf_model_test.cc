// Tests of the LittleDog MJCF model: hfield mapping, MuJoCo's feet against trajlib's FK.
#include "drivers/dog/sim/mjcf_model.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "drivers/dog/kinematics.h"

namespace trajlib::dog::sim {
namespace {

// A 5 x 4 node map at 2 cm, origin (0.3, -0.1), heights varying in both directions.
Heightmap Ramp() {
  Heightmap h(0.3, -0.1, 0.02, 5, 4);
  for (int iy = 0; iy < 4; ++iy) {
    for (int ix = 0; ix < 5; ++ix) h.at(ix, iy) = 0.2 + 0.01 * ix - 0.003 * iy * iy;
  }
  return h;
}

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// Loads the MJCF through a temporary file and fills the hfield as DogWorld does.
std::unique_ptr<mjModel, ModelDeleter> Load(const Heightmap& terrain) {
  StatusOr<std::string> xml = BuildMjcf(terrain);
  EXPECT_TRUE(xml.ok()) << xml.status().ToString();
  std::string path(testing::TempDir());
  path.append("/littledog_test.xml");
  std::ofstream(path) << *xml;
  char error[1000] = {0};
  std::unique_ptr<mjModel, ModelDeleter> m(mj_loadXML(path.c_str(), nullptr, error, 1000));
  std::remove(path.c_str());
  EXPECT_NE(m, nullptr) << error;
  if (m == nullptr) return m;
  const HfieldLayout hf = *MakeHfield(terrain, MjcfOptions{}.hfield_base);
  std::copy(hf.data.begin(), hf.data.end(), m->hfield_data + m->hfield_adr[0]);
  return m;
}

// The physics heightfield of a fine terrain: every k-th node, the same extent, the nodes
// terrain nodes; a terrain it cannot subsample evenly, or one coarse enough, stays as it is.
TEST(DogMjcfTest, PhysicsTerrainSubsamplesFineTerrains) {
  Heightmap fine(0.1, -0.3, 0.005, 301, 121);
  for (int iy = 0; iy < fine.ny(); ++iy) {
    for (int ix = 0; ix < fine.nx(); ++ix) fine.at(ix, iy) = 0.001 * ix + 0.01 * std::sin(iy);
  }
  const Heightmap coarse = PhysicsTerrain(fine, 0.01);
  EXPECT_EQ(coarse.nx(), 151);
  EXPECT_EQ(coarse.ny(), 61);
  EXPECT_DOUBLE_EQ(coarse.resolution(), 0.01);
  EXPECT_DOUBLE_EQ(coarse.x0(), fine.x0());
  EXPECT_DOUBLE_EQ(coarse.y0(), fine.y0());
  EXPECT_NEAR(coarse.size_x(), fine.size_x(), 1e-12);
  EXPECT_NEAR(coarse.size_y(), fine.size_y(), 1e-12);
  for (int iy = 0; iy < coarse.ny(); iy += 7) {
    for (int ix = 0; ix < coarse.nx(); ix += 5) {
      EXPECT_EQ(coarse.at(ix, iy), fine.at(2 * ix, 2 * iy)) << ix << " " << iy;
    }
  }
  // 0.015 m: every 3rd node (3 divides 300 and 120); 0.012 m: every 2nd (2.4 rounds down).
  EXPECT_EQ(PhysicsTerrain(fine, 0.015).nx(), 101);
  EXPECT_EQ(PhysicsTerrain(fine, 0.012).nx(), 151);
  EXPECT_EQ(PhysicsTerrain(fine, 0).nx(), 301);      // off
  EXPECT_EQ(PhysicsTerrain(fine, 0.004).nx(), 301);  // the terrain is coarse enough
  const Heightmap odd(0, 0, 0.005, 300, 121);        // 299 cells: no k > 1 divides them evenly
  EXPECT_EQ(PhysicsTerrain(odd, 0.01).nx(), 300);
}

TEST(DogMjcfTest, HfieldLayoutMatchesTheHeightmap) {
  const Heightmap h = Ramp();
  StatusOr<HfieldLayout> hf = MakeHfield(h, 0.05);
  ASSERT_TRUE(hf.ok()) << hf.status().ToString();
  EXPECT_EQ(hf->nrow, 4);  // y
  EXPECT_EQ(hf->ncol, 5);  // x
  EXPECT_NEAR(hf->size(0), 0.04, 1e-12);
  EXPECT_NEAR(hf->size(1), 0.03, 1e-12);
  EXPECT_NEAR(hf->size(2), h.MaxHeight() - h.MinHeight(), 1e-12);
  EXPECT_NEAR(hf->size(3), 0.05, 1e-12);
  EXPECT_NEAR(hf->pos.x(), 0.34, 1e-12);
  EXPECT_NEAR(hf->pos.y(), -0.07, 1e-12);
  EXPECT_NEAR(hf->pos.z(), h.MinHeight(), 1e-12);
  ASSERT_EQ(hf->data.size(), 20u);
  for (int iy = 0; iy < 4; ++iy) {
    for (int ix = 0; ix < 5; ++ix) {
      const float v = hf->data[iy * 5 + ix];
      EXPECT_GE(v, 0.0f);
      EXPECT_LE(v, 1.0f);
      EXPECT_NEAR(hf->pos.z() + hf->size(2) * v, h.at(ix, iy), 1e-7);
    }
  }
}

TEST(DogMjcfTest, FlatMapGetsAPositiveElevation) {
  StatusOr<HfieldLayout> hf = MakeHfield(Heightmap(0, 0, 0.01, 3, 3, 0.25), 0.05);
  ASSERT_TRUE(hf.ok());
  EXPECT_GT(hf->size(2), 0.0);
  EXPECT_NEAR(hf->pos.z(), 0.25, 1e-12);
  for (float v : hf->data) EXPECT_EQ(v, 0.0f);
}

TEST(DogMjcfTest, RejectsBadTerrainAndOptions) {
  EXPECT_FALSE(MakeHfield(Heightmap(0, 0, 0.01, 1, 5), 0.05).ok());
  Heightmap nan(0, 0, 0.01, 3, 3);
  nan.at(1, 1) = std::nan("");
  EXPECT_TRUE(MakeHfield(nan, 0.05).status().IsInvalidArgument());
  EXPECT_FALSE(MakeHfield(Ramp(), 0.0).ok());
  MjcfOptions bad;
  bad.servo.kp = -1;
  EXPECT_TRUE(BuildMjcf(Ramp(), bad).status().IsInvalidArgument());
}

// MuJoCo's surface, found by casting rays straight down, equals Heightmap::Height at every node
// and along the grid lines (MuJoCo triangulates cells; both are linear along cell edges).
TEST(DogMjcfTest, MuJoCoSurfaceEqualsHeightmapHeight) {
  const Heightmap h = Ramp();
  auto m = Load(h);
  ASSERT_NE(m, nullptr);
  std::unique_ptr<mjData, DataDeleter> d(mj_makeData(m.get()));
  // Park the dog far away so that the rays see only the terrain.
  d->qpos[m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "root")]] = 100.0;
  mj_forward(m.get(), d.get());
  const int terrain = mj_name2id(m.get(), mjOBJ_GEOM, "terrain");
  ASSERT_GE(terrain, 0);
  mjtByte groups[mjNGROUP] = {1, 1, 1, 1, 1, 1};
  auto ray_height = [&](double x, double y) {
    const mjtNum p[3] = {x, y, 2.0}, v[3] = {0, 0, -1};
    int geom = -1;
    const mjtNum t = mj_ray(m.get(), d.get(), p, v, groups, 1, -1, &geom);
    EXPECT_EQ(geom, terrain) << x << ", " << y;
    return 2.0 - t;
  };
  for (int iy = 0; iy < h.ny(); ++iy) {
    for (int ix = 0; ix < h.nx(); ++ix) {
      const Eigen::Vector2d p = h.NodePosition(ix, iy);
      // Nudge edge nodes inside so the ray hits the hfield rather than grazing its border.
      const double x = std::clamp(p.x(), h.x0() + 1e-6, h.x_max() - 1e-6);
      const double y = std::clamp(p.y(), h.y0() + 1e-6, h.y_max() - 1e-6);
      EXPECT_NEAR(ray_height(x, y), h.Height(x, y), 1e-5) << ix << ", " << iy;
    }
  }
  for (const auto& [x, y] : {std::pair{0.31, -0.08}, std::pair{0.33, -0.05}}) {
    EXPECT_NEAR(ray_height(x, y), h.Height(x, y), 1e-5) << x << ", " << y;
  }
}

// The foot spheres' centres in MuJoCo equal trajlib_dog's forward kinematics for random joint
// angles inside the limits and a random trunk pose: the MJCF follows model.h's convention.
TEST(DogMjcfTest, MuJoCoFeetEqualForwardKinematics) {
  auto m = Load(Heightmap(-1, -1, 0.1, 21, 21));
  ASSERT_NE(m, nullptr);
  std::unique_ptr<mjData, DataDeleter> d(mj_makeData(m.get()));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int root = m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "root")];
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Isometry3d trunk = Eigen::Isometry3d::Identity();
    trunk.translation() = Eigen::Vector3d(u(rng), u(rng), 0.2 + 0.1 * u(rng));
    const Eigen::Quaterniond quat = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    trunk.linear() = quat.toRotationMatrix();
    mjtNum* q = d->qpos + root;
    q[0] = trunk.translation().x();
    q[1] = trunk.translation().y();
    q[2] = trunk.translation().z();
    q[3] = quat.w();
    q[4] = quat.x();
    q[5] = quat.y();
    q[6] = quat.z();
    Vector12d angles;
    for (Leg leg : kAllLegs) {
      for (Joint j : {kHipRoll, kHipPitch, kKnee}) {
        const JointLimit lim = Limit(leg, j);
        const double a = lim.lower + (lim.upper - lim.lower) * 0.5 * (1 + u(rng));
        angles[JointIndex(leg, j)] = a;
        const int jid = mj_name2id(m.get(), mjOBJ_JOINT, JointElementName(leg, j).c_str());
        ASSERT_GE(jid, 0);
        d->qpos[m->jnt_qposadr[jid]] = a;
      }
    }
    mj_kinematics(m.get(), d.get());
    const Vector12d fk = FootPositions(trunk, angles);
    for (Leg leg : kAllLegs) {
      const int g = mj_name2id(m.get(), mjOBJ_GEOM, FootGeomName(leg).c_str());
      ASSERT_GE(g, 0);
      EXPECT_NEAR(m->geom_size[3 * g], kFootRadius, 1e-12);
      const Eigen::Vector3d mj(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                               d->geom_xpos[3 * g + 2]);
      EXPECT_LT((mj - fk.segment<3>(3 * leg)).norm(), 1e-9) << LegName(leg) << " trial " << trial;
    }
  }
}

TEST(DogMjcfTest, MassesAddUpToTheModel) {
  auto m = Load(Heightmap(-1, -1, 0.1, 21, 21));
  ASSERT_NE(m, nullptr);
  double total = 0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  EXPECT_NEAR(total, kTotalMass, 1e-9);
  EXPECT_EQ(m->nu, kNumJoints);
  EXPECT_NEAR(m->opt.timestep, 0.002, 1e-15);
}

}  // namespace
}  // namespace trajlib::dog::sim
