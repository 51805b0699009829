// Tests of the PCA basis of local features (thesis fig 4.5).
#include "server/dog/transfer/pca_basis.h"

#include <gtest/gtest.h>

#include <random>

#include "server/dog/transfer/basis_record.h"
#include "server/dog/transfer/default_basis.h"
#include "server/dog/transfer/local_feature.h"

namespace trajlib::dog::transfer {
namespace {

// 200 features that are combinations of 3 fixed random directions plus a mean.
Eigen::MatrixXd RankThree(Eigen::MatrixXd* directions) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixXd d(kFeatureSize, 3);
  for (Eigen::Index i = 0; i < d.size(); ++i) d.data()[i] = n(rng);
  Eigen::VectorXd mean(kFeatureSize);
  for (Eigen::Index i = 0; i < mean.size(); ++i) mean[i] = 0.01 * n(rng);
  Eigen::MatrixXd f(kFeatureSize, 200);
  for (Eigen::Index k = 0; k < f.cols(); ++k) {
    f.col(k) = mean + d * Eigen::Vector3d(3 * n(rng), 2 * n(rng), n(rng)) * 0.01;
  }
  if (directions != nullptr) *directions = d;
  return f;
}

TEST(PcaBasisTest, RankThreeFeaturesNeedThreeComponentsAndReconstructExactly) {
  const Eigen::MatrixXd f = RankThree(nullptr);
  const StatusOr<PcaBasis> b = PcaBasis::Fit(f, 0.999999);
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(b->components(), 3);
  EXPECT_EQ(b->training_features(), 200);
  EXPECT_EQ(b->energy_curve().size(), kFeatureSize);
  EXPECT_NEAR(b->energy_curve()[2], 1.0, 1e-9);
  for (Eigen::Index k = 1; k < b->energy_curve().size(); ++k) {
    EXPECT_GE(b->energy_curve()[k], b->energy_curve()[k - 1]);
  }
  EXPECT_TRUE((b->basis().transpose() * b->basis()).isIdentity(1e-9));
  Eigen::VectorXd c;
  for (Eigen::Index k = 0; k < f.cols(); k += 17) {
    const Feature x = f.col(k);
    b->Project(x, &c);
    ASSERT_EQ(c.size(), 3);
    EXPECT_LT((b->Reconstruct(c) - x).norm(), 1e-9 * (1 + x.norm()));
  }
}

TEST(PcaBasisTest, FewerComponentsLeaveTheSmallestVarianceOut) {
  const Eigen::MatrixXd f = RankThree(nullptr);
  const PcaBasis b = PcaBasis::Fit(f, 0.999999).value();
  // Energies of the components fall: the first two carry most of it (variances 9 : 4 : 1 along
  // random, nearly orthogonal directions of similar length).
  EXPECT_GT(b.energy_curve()[1], 0.8);
  EXPECT_LT(b.energy_curve()[1], 0.99);
  const PcaBasis two = b.Truncated(2);
  EXPECT_EQ(two.components(), 2);
  double err2 = 0, err3 = 0;
  Eigen::VectorXd c;
  for (Eigen::Index k = 0; k < f.cols(); ++k) {
    const Feature x = f.col(k);
    two.Project(x, &c);
    err2 += (two.Reconstruct(c) - x).squaredNorm();
    b.Project(x, &c);
    err3 += (b.Reconstruct(c) - x).squaredNorm();
  }
  EXPECT_GT(err2, 1e3 * err3);
  // The lost energy is the residual: (1 − energy[1]) of the total variance.
  const double total = (f.colwise() - f.rowwise().mean()).squaredNorm();
  EXPECT_NEAR(err2 / total, 1 - b.energy_curve()[1], 1e-6);
  // Project with k takes the first k coefficients.
  const Feature x = f.col(0);
  Eigen::VectorXd all, first;
  b.Project(x, &all);
  b.Project(x, &first, 2);
  ASSERT_EQ(first.size(), 2);
  EXPECT_LT((first - all.head(2)).norm(), 1e-12);
}

TEST(PcaBasisTest, KeepsWhatReachesTheEnergy) {
  const Eigen::MatrixXd f = RankThree(nullptr);
  const PcaBasis b = PcaBasis::Fit(f, 0.5).value();
  EXPECT_EQ(b.components(), 1);  // the first carries 9/14 of the variance, roughly
  EXPECT_GE(b.energy_curve()[0], 0.5);
}

TEST(PcaBasisTest, RefusesBadInput) {
  EXPECT_FALSE(PcaBasis::Fit(Eigen::MatrixXd::Zero(10, 5)).ok());
  EXPECT_FALSE(PcaBasis::Fit(Eigen::MatrixXd::Zero(kFeatureSize, 1)).ok());
  EXPECT_FALSE(PcaBasis::Fit(Eigen::MatrixXd::Zero(kFeatureSize, 5)).ok());  // no variance
  Eigen::MatrixXd f = RankThree(nullptr);
  EXPECT_FALSE(PcaBasis::Fit(f, 0).ok());
  EXPECT_FALSE(PcaBasis::Fit(f, 1.5).ok());
  f(3, 4) = std::nan("");
  EXPECT_FALSE(PcaBasis::Fit(f).ok());
}

TEST(PcaBasisTest, FromPartsRoundTripsAndRefusesNonOrthonormalComponents) {
  const PcaBasis b = PcaBasis::Fit(RankThree(nullptr), 0.999999).value();
  const StatusOr<PcaBasis> again =
      PcaBasis::FromParts(b.mean(), b.basis(), b.energy_curve(), b.training_features());
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->components(), 3);
  Eigen::MatrixXd skewed = b.basis();
  skewed.col(1) += 0.1 * skewed.col(0);
  EXPECT_FALSE(PcaBasis::FromParts(b.mean(), skewed, b.energy_curve(), 200).ok());
  Eigen::VectorXd falling = b.energy_curve();
  falling[5] = 0.1;
  EXPECT_FALSE(PcaBasis::FromParts(b.mean(), b.basis(), falling, 200).ok());
  EXPECT_FALSE(
      PcaBasis::FromParts(Eigen::VectorXd::Zero(3), b.basis(), b.energy_curve(), 200).ok());
}

TEST(PcaBasisTest, ARecordRoundTripsEveryNumber) {
  const PcaBasis b = PcaBasis::Fit(RankThree(nullptr), 0.999999).value();
  const records::TransferBasis r = BasisToRecord(b, "default", {"rocks-1", "gap-1"}, 0.999999);
  EXPECT_EQ(r.feature_size(), static_cast<uint32_t>(kFeatureSize));
  EXPECT_EQ(r.components(), 3u);
  EXPECT_EQ(r.terrains_size(), 2);
  const StatusOr<PcaBasis> back = BasisFromRecord(r);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->mean(), b.mean());
  EXPECT_EQ(back->basis(), b.basis());
  EXPECT_EQ(back->energy_curve(), b.energy_curve());
  EXPECT_EQ(back->training_features(), 200);
  records::TransferBasis wrong = r;
  wrong.set_feature_size(400);
  EXPECT_FALSE(BasisFromRecord(wrong).ok());
  wrong = r;
  wrong.mutable_basis()->RemoveLast();
  EXPECT_FALSE(BasisFromRecord(wrong).ok());
}

TEST(PcaBasisTest, TheDefaultBasisIsFittedOnEveryTerrainKind) {
  const std::vector<BasisTerrain> terrains = DefaultBasisTerrains();
  ASSERT_EQ(terrains.size(), 6u);
  EXPECT_EQ(terrains.front().name, "flat-2b-s1");
  EXPECT_EQ(terrains.back().name, "barrier-2b-s1");
  const StatusOr<PcaBasis> basis = FitBasis(terrains, 0.95, 0.05);
  ASSERT_TRUE(basis.ok()) << basis.status().ToString();
  EXPECT_GE(basis->energy_curve()[basis->components() - 1], 0.95);
  EXPECT_GT(basis->training_features(), 100);
  // A terrain too small for one feature window: nothing to fit.
  EXPECT_EQ(FitBasis({{"tiny", Heightmap(0, 0, 0.01, 5, 5, 0.0)}}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(FitBasis(terrains, 0.95, 0).status().code(), StatusCode::kInvalidArgument);
  // The default terrains at the default spacing are well within the bound on training origins.
  std::size_t origins = 0;
  for (const BasisTerrain& t : terrains)
    origins += OriginGrid(t.terrain, kBasisSampleSpacing).count();
  EXPECT_LT(origins, kMaxBasisFeatures / 2) << origins;
  // Terrains holding more are refused before any feature is sampled: 5 m x 5 m at 2 cm.
  const StatusOr<PcaBasis> big =
      FitBasis({{"big", Heightmap(0, 0, 0.05, 101, 101, 0.0)}}, 0.95, 0.02);
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(big.status().message().find("63001 feature windows"), std::string::npos)
      << big.status().ToString();
}

}  // namespace
}  // namespace trajlib::dog::transfer
