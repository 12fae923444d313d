#include <gtest/gtest.h>

#include <omp.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "error_message.h"
#include "gombf/core/random.h"
#include "gombf/regression/detail/dense_kernels.h"
#include "gombf/regression/detail/fern_training.h"
#include "gombf/regression/synthetic_fern_problem.h"

namespace gombf::fern_detail {
namespace {

FeatureMatrix RandomPixels(int samples, int features, uint64_t seed) {
  FeatureMatrix pixels(samples, features);
  Rng rng(seed);
  for (uint8_t& v : pixels.values) v = static_cast<uint8_t>(UniformInt(rng, 0, 255));
  return pixels;
}

TEST(FernTraining, PixelStatisticsMatchADirectComputation) {
  const FeatureMatrix pixels = RandomPixels(700, 13, 1);  // not a multiple of the 256-row chunks
  PixelStatistics stats;
  ParallelTasks(2, [&] { stats = ComputePixelStatistics(pixels); });
  Eigen::MatrixXd x(700, 13);
  for (int n = 0; n < 700; ++n)
    for (int m = 0; m < 13; ++m) x(n, m) = pixels.row(n)[m];
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - mean;
  const Eigen::MatrixXd covariance = centred.transpose() * centred / 700.0;
  EXPECT_LT((stats.covariance - covariance).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((stats.sum.transpose() - x.colwise().sum()).cwiseAbs().maxCoeff(), 1e-9);
  for (int m = 0; m < 13; ++m)
    for (int n = 0; n < 700; ++n) ASSERT_EQ(stats.column(m)[n], pixels.row(n)[m]);
}

TEST(FernTraining, SelectsTheMostCorrelatedDifference) {
  // y = x2 − x5 + small noise: corr(y, x2 − x5) ≈ 1, every other pair is far lower.
  const FeatureMatrix pixels = RandomPixels(2000, 9, 2);
  PixelStatistics stats = ComputePixelStatistics(pixels);
  Eigen::VectorXd y(2000);
  Rng rng(3);
  for (int n = 0; n < 2000; ++n) y[n] = int{pixels.row(n)[2]} - int{pixels.row(n)[5]} + 5 * StandardNormal(rng);
  Eigen::VectorXd cov = Eigen::VectorXd::Zero(9);
  const double y_mean = y.mean();
  for (int n = 0; n < 2000; ++n)
    for (int m = 0; m < 9; ++m) cov[m] += (y[n] - y_mean) * pixels.row(n)[m] / 2000.0;
  EXPECT_EQ(SelectPixelPair(cov, stats.covariance, 2000), std::make_pair(2, 5));
  EXPECT_EQ(SelectPixelPair(-cov, stats.covariance, 2000),
            std::make_pair(2, 5));  // |corr|: the sign is the threshold's
}

TEST(FernTraining, IdenticalPixelsAreNeverSelected) {
  FeatureMatrix pixels = RandomPixels(500, 4, 4);
  for (int n = 0; n < 500; ++n) pixels.row(n)[1] = pixels.row(n)[0];  // x0 − x1 ≡ 0
  PixelStatistics stats = ComputePixelStatistics(pixels);
  Eigen::VectorXd cov(4);
  cov << 100, -100, 0.1, 0.2;  // would make (0, 1) the winner if its zero variance were not skipped
  const auto pair = SelectPixelPair(cov, stats.covariance, 500);
  EXPECT_NE(pair, std::make_pair(0, 1));
  FeatureMatrix constant(50, 3);
  std::fill(constant.values.begin(), constant.values.end(), 7);
  stats = ComputePixelStatistics(constant);
  EXPECT_EQ(SelectPixelPair(Eigen::VectorXd::Ones(3), stats.covariance, 50), std::make_pair(0, 1));
}

TEST(FernTraining, BlockedCholeskyMatchesEigen) {
  const int n = 600;  // two full 256 blocks and a partial one
  Rng rng(5);
  Eigen::MatrixXd a(n, n + 10);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = StandardNormal(rng);
  Eigen::MatrixXd spd = a * a.transpose() + Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd rhs(n, 7);
  for (int i = 0; i < rhs.size(); ++i) rhs.data()[i] = StandardNormal(rng);
  const Eigen::MatrixXd expected = spd.llt().solve(rhs);
  Eigen::MatrixXd factor = spd;
  Eigen::MatrixXd x = rhs;
  ParallelTasks(2, [&] {
    BlockedCholesky(factor, "test matrix");
    CholeskySolveInPlace(factor, x);
  });
  EXPECT_LT((x - expected).cwiseAbs().maxCoeff(), 1e-8 * expected.cwiseAbs().maxCoeff());
  const Eigen::MatrixXd lower = factor.triangularView<Eigen::Lower>();
  EXPECT_LT((lower * lower.transpose() - spd).cwiseAbs().maxCoeff(), 1e-9 * spd.cwiseAbs().maxCoeff());

  Eigen::MatrixXd indefinite = spd;
  indefinite(300, 300) = -1;
  EXPECT_EQ(testing::ErrorMessageOf([&] { BlockedCholesky(indefinite, "test matrix"); }),
            "test matrix: the matrix is not positive definite (diagonal block 2 of 3)");
}

TEST(FernTraining, SinglePrecisionBlockedCholeskyMatchesEigen) {
  // The ridge system is factorised in float: a well-conditioned SPD matrix solves to float accuracy.
  const int n = 600;
  Rng rng(15);
  Eigen::MatrixXd a(n, n + 10);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = StandardNormal(rng);
  const Eigen::MatrixXd spd = a * a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd rhs(n, 7);
  for (int i = 0; i < rhs.size(); ++i) rhs.data()[i] = StandardNormal(rng);
  const Eigen::MatrixXd expected = spd.llt().solve(rhs);
  Eigen::MatrixXf factor = spd.cast<float>();
  Eigen::MatrixXf x = rhs.cast<float>();
  ParallelTasks(2, [&] {
    BlockedCholesky(factor, "test matrix");
    CholeskySolveInPlace(factor, x);
  });
  EXPECT_LT((x.cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-4 * expected.cwiseAbs().maxCoeff());
  Eigen::MatrixXf indefinite = spd.cast<float>();
  indefinite(300, 300) = -1;
  EXPECT_EQ(testing::ErrorMessageOf([&] { BlockedCholesky(indefinite, "test matrix"); }),
            "test matrix: the matrix is not positive definite (diagonal block 2 of 3)");
}

// libgomp runs a taskloop of more than 64 tasks per thread serially on the thread that meets it; the
// ridge system's 320 fern rows and the Cholesky's hundreds of tiles once did. TaskLoop must spread
// hundreds of items over the team and still do each exactly once.
TEST(FernTraining, TaskLoopSpreadsHundredsOfItemsOverBothThreads) {
  constexpr int kItems = 780;  // the tiles of the first step of a 10,240² factorisation
  std::vector<int> thread_of(kItems, -1);
  std::vector<int> done(kItems, 0);
  ParallelTasks(2, [&] {
    TaskLoop(kItems, [&](int i) {
      const double until = omp_get_wtime() + 50e-6;  // work long enough for the second thread to join
      while (omp_get_wtime() < until) {
      }
      thread_of[i] = omp_get_thread_num();
      ++done[i];
    });
  });
  EXPECT_EQ(std::count(done.begin(), done.end(), 1), kItems);
  EXPECT_GT(std::count(thread_of.begin(), thread_of.end(), 0), 0);
  EXPECT_GT(std::count(thread_of.begin(), thread_of.end(), 1), 0) << "every item ran on the thread that met the loop";
}

TEST(FernTraining, RidgeSystemEqualsADirectCountForAnyThreadCount) {
  // ΦᵀΦ counts and ΦᵀY sums against a direct computation; K = 7 is not a multiple of the four ferns
  // counted per pass, N = 5,000 spans several ΦᵀY blocks.
  const int N = 5000, K = 7, depth = 3, L = 8, P = 3;
  Rng rng(16);
  std::vector<uint8_t> leaf(static_cast<size_t>(K) * N);
  for (auto& l : leaf) l = static_cast<uint8_t>(UniformInt(rng, 0, L - 1));
  Eigen::MatrixXf targets(N, P);
  for (int i = 0; i < targets.size(); ++i) targets.data()[i] = static_cast<float>(StandardNormal(rng));
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(K * L, K * L);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(K * L, P);
  for (int n = 0; n < N; ++n)
    for (int j = 0; j < K; ++j) {
      const int row = j * L + leaf[static_cast<size_t>(j) * N + n];
      for (int p = 0; p < P; ++p) rhs(row, p) += targets(n, p);
      for (int k = 0; k <= j; ++k) gram(row, k * L + leaf[static_cast<size_t>(k) * N + n]) += 1;
    }
  RidgeSystem one, two;
  ParallelTasks(1, [&] { one = BuildRidgeSystem(leaf, K, depth, targets); });
  ParallelTasks(2, [&] { two = BuildRidgeSystem(leaf, K, depth, targets); });
  for (int j = 0; j < K * L; ++j)
    for (int k = 0; k <= j; ++k) ASSERT_EQ(one.gram(j, k), gram(j, k)) << j << ", " << k;
  EXPECT_LT((one.rhs - rhs).cwiseAbs().maxCoeff(), 1e-3);
  // Only the lower triangle is the system (the rest of a large matrix is never written).
  EXPECT_EQ(Eigen::MatrixXf(one.gram.triangularView<Eigen::Lower>()),
            Eigen::MatrixXf(two.gram.triangularView<Eigen::Lower>()));
  EXPECT_EQ(one.rhs, two.rhs);
}

TEST(FernTraining, RidgeSolveOfSeveralTilesMatchesADenseSolve) {
  // D = 12 · 32 = 384 spans two factorisation tiles, so the ridge matrix has an upper part that is never
  // written. Solving (kept system: float and double factorisation of a copy; then in place) must match a
  // dense solve of the symmetric system counted directly.
  const int N = 4000, K = 12, depth = 5, L = 32, P = 2, D = K * L;
  Rng rng(31);
  std::vector<uint8_t> leaf(static_cast<size_t>(K) * N);
  for (auto& l : leaf) l = static_cast<uint8_t>(UniformInt(rng, 0, L - 1));
  Eigen::MatrixXf targets(N, P);
  for (int i = 0; i < targets.size(); ++i) targets.data()[i] = static_cast<float>(StandardNormal(rng));
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(D, D), rhs = Eigen::MatrixXd::Zero(D, P);
  for (int n = 0; n < N; ++n)
    for (int j = 0; j < K; ++j) {
      const int row = j * L + leaf[static_cast<size_t>(j) * N + n];
      rhs.row(row) += targets.row(n).cast<double>();
      for (int k = 0; k < K; ++k) gram(row, k * L + leaf[static_cast<size_t>(k) * N + n]) += 1;
    }
  RidgeSystem system;
  ParallelTasks(2, [&] { system = BuildRidgeSystem(leaf, K, depth, targets); });
  // Only the lower triangle is the system: whatever lies above it must not reach the solution.
  for (int c = 1; c < D; ++c) system.gram.col(c).head(c).setConstant(std::numeric_limits<float>::quiet_NaN());
  for (const double ridge : {0.5, 0.005}) {  // float, then double (relative λ < 0.01)
    const double lambda = ridge * N / L;
    const Eigen::MatrixXd expected = (gram + lambda * Eigen::MatrixXd::Identity(D, D)).llt().solve(rhs);
    std::vector<float> w;
    ParallelTasks(2, [&] { w = SolveRidgeSystem(system, ridge, true); });
    for (int i = 0; i < D; ++i)
      for (int p = 0; p < P; ++p)
        ASSERT_NEAR(w[static_cast<size_t>(i) * P + p], expected(i, p), 2e-4) << i << ", " << p;
  }
  const Eigen::MatrixXd expected = (gram + 0.5 * N / L * Eigen::MatrixXd::Identity(D, D)).llt().solve(rhs);
  std::vector<float> w;
  ParallelTasks(2, [&] { w = SolveRidgeSystem(system, 0.5, false); });
  for (int i = 0; i < D; ++i)
    for (int p = 0; p < P; ++p) ASSERT_NEAR(w[static_cast<size_t>(i) * P + p], expected(i, p), 2e-4) << i << ", " << p;
}

TEST(FernTraining, RidgeRefitOfOneFernIsTheShrunkLeafMean) {
  // With a single fern, ΦᵀΦ is diagonal (the leaf counts): the ridge solution is Σ y / (count + λ).
  const int N = 1000, depth = 3;
  Rng rng(6);
  std::vector<uint8_t> leaf(N);
  Eigen::MatrixXf targets(N, 2);
  for (int n = 0; n < N; ++n) {
    leaf[n] = static_cast<uint8_t>(UniformInt(rng, 0, 7));
    targets(n, 0) = static_cast<float>(leaf[n] + StandardNormal(rng));
    targets(n, 1) = static_cast<float>(-2.0 * leaf[n]);
  }
  for (const double ridge : {0.2, 0.005}) {  // factorised in float, and in double (relative λ < 0.01)
    const std::vector<float> w = GlobalLeafRefit(leaf, 1, depth, targets, ridge);
    const double lambda = ridge * N / 8;
    for (int l = 0; l < 8; ++l) {
      double sum0 = 0, sum1 = 0;
      int count = 0;
      for (int n = 0; n < N; ++n)
        if (leaf[n] == l) {
          sum0 += targets(n, 0);
          sum1 += targets(n, 1);
          ++count;
        }
      EXPECT_NEAR(w[l * 2 + 0], sum0 / (count + lambda), 1e-4);
      EXPECT_NEAR(w[l * 2 + 1], sum1 / (count + lambda), 1e-4);
    }
  }
}

TEST(FernTraining, ModulesTrainedTogetherEqualEachTrainedAlone) {
  // The joint pass shares the samples between modules but keeps every module's sums in its own order:
  // each module's ferns, leaves and training leaves are bit-identical to training it on its own, with one
  // thread or two. Modules of different widths and fern counts (the last rounds run one module only);
  // N spans several sample chunks and steps.
  const int N = 9000, M = 40, P = 9;
  const FeatureMatrix pixels = RandomPixels(N, M, 21);
  Rng rng(22);
  Eigen::MatrixXf targets(N, P);
  for (int n = 0; n < N; ++n)
    for (int p = 0; p < P; ++p)
      targets(n, p) = static_cast<float>((pixels.row(n)[p] - pixels.row(n)[p + 10]) / 50.0 + 0.3 * StandardNormal(rng));
  const std::vector<FernModule> modules = {{0, 6, 5, 11}, {6, 1, 3, 12}, {7, 2, 4, 13}};
  FernTrainingOptions options;
  options.depth = 4;
  options.shrinkage = 20;
  PixelStatistics stats;
  ModularBoostedFerns together, together_two_threads;
  std::vector<ModularBoostedFerns> alone(modules.size());
  ParallelTasks(1, [&] {
    stats = ComputePixelStatistics(pixels);
    together = TrainModularBoostedFerns(pixels, stats, targets, modules, options, 5);
    for (size_t i = 0; i < modules.size(); ++i)
      alone[i] = TrainModularBoostedFerns(pixels, stats, targets, {modules[i]}, options, 5);
  });
  ParallelTasks(2,
                [&] { together_two_threads = TrainModularBoostedFerns(pixels, stats, targets, modules, options, 5); });
  size_t fern_offset = 0;
  for (size_t i = 0; i < modules.size(); ++i) {
    const BoostedFerns& joint = together.modules[i];
    const BoostedFerns& own = alone[i].modules[0];
    ASSERT_EQ(joint.num_ferns(), modules[i].ferns);
    for (size_t t = 0; t < own.tests.size(); ++t) {
      EXPECT_EQ(joint.tests[t].feature_a, own.tests[t].feature_a) << "module " << i << " test " << t;
      EXPECT_EQ(joint.tests[t].feature_b, own.tests[t].feature_b) << "module " << i << " test " << t;
      EXPECT_EQ(joint.tests[t].threshold, own.tests[t].threshold) << "module " << i << " test " << t;
    }
    EXPECT_EQ(joint.leaves, own.leaves) << "module " << i;
    EXPECT_EQ(joint.residual_sum_squares, own.residual_sum_squares) << "module " << i;
    EXPECT_EQ(joint.leaves, together_two_threads.modules[i].leaves) << "module " << i;
    const size_t rows = static_cast<size_t>(modules[i].ferns) * N;
    ASSERT_EQ(alone[i].training_leaf.size(), rows);
    EXPECT_TRUE(std::equal(alone[i].training_leaf.begin(), alone[i].training_leaf.end(),
                           together.training_leaf.begin() + static_cast<std::ptrdiff_t>(fern_offset)))
        << "module " << i;
    fern_offset += rows;
    // The ferns fit: the residual is below the target's own sum of squares.
    for (int q = 0; q < modules[i].num_outputs; ++q)
      EXPECT_LT(own.residual_sum_squares[q], targets.col(modules[i].first_output + q).squaredNorm()) << q;
  }
  EXPECT_TRUE(std::equal(together.training_leaf.begin(), together.training_leaf.end(),
                         together_two_threads.training_leaf.begin()));
}

TEST(FernTraining, FloatKernelIsOneFusedMultiplyAddChainPerElement) {
  // C −= A·B where every element of A·B is fma(a_p, b_p, ·) over p in order from zero: then the AVX2 and
  // AVX-512 kernels (ctest runs this at each level) give the same bits. Odd sizes cover the padded edges.
  if (GemmKernelNameFloat() == "baseline") GTEST_SKIP() << "Eigen's float product on baseline x86-64";
  const int m = 37, n = 13, k = 29;
  Rng rng(8);
  std::vector<float> a(static_cast<size_t>(m) * k), b(static_cast<size_t>(k) * n), c(static_cast<size_t>(m) * n);
  for (float& v : a) v = static_cast<float>(StandardNormal(rng));
  for (float& v : b) v = static_cast<float>(StandardNormal(rng));
  for (float& v : c) v = static_cast<float>(StandardNormal(rng));
  std::vector<float> expected = c;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < m; ++i) {
      float sum = 0.f;
      for (int p = 0; p < k; ++p)
        sum = std::fma(a[static_cast<size_t>(p) * m + i], b[static_cast<size_t>(j) * k + p], sum);
      expected[static_cast<size_t>(j) * m + i] -= sum;
    }
  GemmSubtract(c.data(), m, {a.data(), 1, m}, {b.data(), 1, k}, m, n, k);
  for (size_t e = 0; e < c.size(); ++e) ASSERT_EQ(c[e], expected[e]) << "element " << e;
}

}  // namespace
}  // namespace gombf::fern_detail
