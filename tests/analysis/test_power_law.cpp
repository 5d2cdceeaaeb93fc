#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis/power_law_fit.h"
#include "analysis/truncated_pareto_fit.h"
#include "synthetic.h"

using namespace sp::analysis;
using namespace sp::analysis::test;

TEST(PowerLaw, ParetoSamplesGiveExponentBackWithinCI) {
  const double alpha = 2.5, xmin = 1e-3;
  auto x = paretoSamples(5000, alpha, xmin, 42);
  // contamination below x_min that the KS choice must cut away
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(1e-4, xmin);
  for (int i = 0; i < 3000; ++i) x.push_back(u(rng));
  PowerLawOptions o;
  o.bootstrap = 100;
  const PowerLawFit f = fitPowerLaw(x, o);
  std::printf("Pareto alpha %.2f: alpha %.4f CI [%.4f, %.4f], beta %.4f, xmin %.3g CI [%.3g, %.3g], n_tail %zu\n", alpha,
              f.alpha, f.alphaCI.lo, f.alphaCI.hi, f.beta, f.xmin, f.xminCI.lo, f.xminCI.hi, f.nTail);
  EXPECT_LE(f.alphaCI.lo, alpha);
  EXPECT_GE(f.alphaCI.hi, alpha);
  EXPECT_LT(f.alphaCI.hi - f.alphaCI.lo, 0.3);  // an informative interval
  EXPECT_NEAR(f.beta, 1 - alpha, 0.1);
  EXPECT_NEAR(std::log10(f.xmin), std::log10(xmin), 0.2);
  EXPECT_GT(f.nTail, 2500u);  // the KS choice of x_min tends to sit a little above the true one
  EXPECT_LT(f.ks, 0.03);
}

TEST(PowerLaw, ShallowCumulativeExponentLikeThePaper) {
  // P(X >= x) ∝ x^-0.78 : alpha = 1.78
  const auto x = paretoSamples(4000, 1.78, 1e-6, 3);
  PowerLawOptions o;
  o.bootstrap = 100;
  const PowerLawFit f = fitPowerLaw(x, o);
  std::printf("Pareto beta -0.78: beta %.4f CI [%.4f, %.4f]\n", f.beta, f.betaCI.lo, f.betaCI.hi);
  EXPECT_LE(f.betaCI.lo, -0.78);
  EXPECT_GE(f.betaCI.hi, -0.78);
}

TEST(PowerLaw, BadInput) {
  EXPECT_THROW(fitPowerLaw(std::vector<double>(5, 1.0)), AnalysisError);
  try {
    fitPowerLaw(std::vector<double>(500, 3.0));
    FAIL();
  } catch (const AnalysisError& e) {
    EXPECT_NE(std::string(e.what()).find("constant"), std::string::npos) << e.what();
  }
  // non-positive values are dropped and counted
  auto x = paretoSamples(500, 2.0, 1.0, 5);
  x.push_back(0.0);
  x.push_back(-1.0);
  PowerLawOptions o;
  o.bootstrap = 0;
  EXPECT_EQ(fitPowerLaw(x, o).nDropped, 2u);
}

TEST(PowerLaw, EmpiricalCcdf) {
  const std::vector<double> x = {1, 2, 2, 3, 4};
  const Ccdf c = empiricalCcdf(x);
  ASSERT_EQ(c.x.size(), 4u);
  EXPECT_DOUBLE_EQ(c.p[0], 1.0);
  EXPECT_DOUBLE_EQ(c.x[1], 2.0);
  EXPECT_DOUBLE_EQ(c.p[1], 0.8);
  EXPECT_DOUBLE_EQ(c.p[3], 0.2);
  const Ccdf big = empiricalCcdf(paretoSamples(100000, 2.0, 1.0, 1), 300);
  EXPECT_LE(big.x.size(), 300u);
  EXPECT_GT(big.x.size(), 100u);
  EXPECT_DOUBLE_EQ(big.p.front(), 1.0);
  EXPECT_NEAR(big.p.back(), 1e-5, 1e-9);
}

TEST(TruncatedPareto, ClosedFormOfThePaper) {
  EXPECT_DOUBLE_EQ(truncatedParetoCcdf(1.0, 0.8, 1.0, 100.0), 1.0);
  EXPECT_DOUBLE_EQ(truncatedParetoCcdf(100.0, 0.8, 1.0, 100.0), 0.0);
  // eq. 12 as printed
  const double x = 7.0, b = 0.8, m = 1.0, M = 100.0;
  const double eq12 = (std::pow(x / m, -b) - std::pow(M / m, -b)) / (1 - std::pow(M / m, -b));
  EXPECT_NEAR(truncatedParetoCcdf(x, b, m, M), eq12, 1e-12);
  EXPECT_NEAR(truncatedParetoCcdf(x, 1e-12, m, M), std::log(M / x) / std::log(M / m), 1e-9);
  // a negative b is a valid (decreasing) ccdf on the bounded support
  EXPECT_GT(truncatedParetoCcdf(10.0, -0.3, m, M), truncatedParetoCcdf(20.0, -0.3, m, M));
}

class TruncatedParetoRecovery : public ::testing::TestWithParam<double> {};

TEST_P(TruncatedParetoRecovery, ParametersBackWithinCI) {
  const double b = GetParam(), m = 2e-6, M = 5e-4;
  const auto x = truncatedParetoSamples(5000, b, m, M, 100 + static_cast<unsigned>(std::abs(b) * 100));
  // 99 % intervals here, so that one unlucky draw of 16 checks is rare; the
  // calibration of the 95 % intervals is tested by repetition below.
  TruncatedParetoOptions o;
  o.bootstrap = 150;
  o.confidence = 0.99;
  const TruncatedParetoFit f = fitTruncatedPareto(x, o);
  std::printf("truncated Pareto b %.2f: b %.4f CI [%.4f, %.4f] (LS %.4f), Emin %.4g CI [%.4g, %.4g], Emax %.4g CI [%.4g, %.4g]\n",
              b, f.b, f.bCI.lo, f.bCI.hi, f.bLeastSquares, f.emin, f.eminCI.lo, f.eminCI.hi, f.emax, f.emaxCI.lo,
              f.emaxCI.hi);
  EXPECT_LE(f.bCI.lo, b);
  EXPECT_GE(f.bCI.hi, b);
  EXPECT_LT(f.bCI.hi - f.bCI.lo, 0.2);
  EXPECT_LE(f.eminCI.lo, m);
  EXPECT_GE(f.eminCI.hi, m);
  EXPECT_LE(f.emaxCI.lo, M);
  EXPECT_GE(f.emaxCI.hi, M);
  EXPECT_NEAR(f.bLeastSquares, b, 0.15);
  EXPECT_LT(f.ks, 0.03);
}

// The 95 % intervals must cover the true value in about 95 % of repeated
// experiments: 40 draws, at least 34 covered (a 95 % interval covers fewer
// than 34 of 40 with probability < 2 %).
TEST(TruncatedPareto, IntervalsCoverTheTruthInRepeatedDraws) {
  int coverB = 0, coverMin = 0, coverMax = 0;
  for (unsigned k = 0; k < 40; ++k) {
    const auto x = truncatedParetoSamples(800, 0.6, 1.0, 200.0, 1000 + k);
    TruncatedParetoOptions o;
    o.bootstrap = 60;
    o.seed = 50 + k;
    const TruncatedParetoFit f = fitTruncatedPareto(x, o);
    coverB += f.bCI.lo <= 0.6 && 0.6 <= f.bCI.hi;
    coverMin += f.eminCI.lo <= 1.0 && 1.0 <= f.eminCI.hi;
    coverMax += f.emaxCI.lo <= 200.0 && 200.0 <= f.emaxCI.hi;
  }
  std::printf("coverage of 95 %% intervals in 40 draws: beta %d, Emin %d, Emax %d\n", coverB, coverMin, coverMax);
  EXPECT_GE(coverB, 34);
  EXPECT_GE(coverMin, 34);
  EXPECT_GE(coverMax, 34);
}

TEST(PowerLaw, IntervalCoversTheTruthInRepeatedDraws) {
  int cover = 0;
  for (unsigned k = 0; k < 40; ++k) {
    const auto x = paretoSamples(800, 2.2, 1.0, 2000 + k);
    PowerLawOptions o;
    o.bootstrap = 60;
    o.maxCandidates = 30;
    o.seed = 70 + k;
    const PowerLawFit f = fitPowerLaw(x, o);
    cover += f.alphaCI.lo <= 2.2 && 2.2 <= f.alphaCI.hi;
  }
  std::printf("coverage of the 95 %% power-law interval in 40 draws: %d\n", cover);
  EXPECT_GE(cover, 34);
}

INSTANTIATE_TEST_SUITE_P(PaperLikeValues, TruncatedParetoRecovery, ::testing::Values(0.78, 0.21, 0.16, -0.29, -0.81));

TEST(TruncatedPareto, LowerCutByKS) {
  // a truncated Pareto above 1e-5 plus small-value noise below
  auto x = truncatedParetoSamples(4000, 0.7, 1e-5, 1e-3, 9);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(1e-7, 1e-5);
  for (int i = 0; i < 3000; ++i) x.push_back(u(rng));
  TruncatedParetoOptions o;
  o.searchLowerCut = true;
  o.bootstrap = 50;
  const TruncatedParetoFit f = fitTruncatedPareto(x, o);
  std::printf("truncated Pareto with KS cut: b %.4f CI [%.4f, %.4f], Emin %.3g\n", f.b, f.bCI.lo, f.bCI.hi, f.emin);
  EXPECT_NEAR(std::log10(f.emin), -5.0, 0.2);
  EXPECT_NEAR(f.b, 0.7, 0.15);
}

TEST(TruncatedPareto, BadInput) {
  EXPECT_THROW(fitTruncatedPareto(std::vector<double>{1, 2, 3}), AnalysisError);
  EXPECT_THROW(fitTruncatedPareto(std::vector<double>(100, 1e-3)), AnalysisError);
}
