#include <gtest/gtest.h>

#include <cmath>

#include "analysis/spectrum.h"
#include "analysis/stats.h"
#include "synthetic.h"

using namespace sp::analysis;
using namespace sp::analysis::test;

namespace {
double slopeOf(const std::vector<double>& x, double dt = 1e-4) {
  const Spectrum s = welchPsd(x, dt);
  return fitSpectralSlope(s).slope;
}
}  // namespace

TEST(Spectrum, WhiteNoiseHasSlopeZero) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const double s = slopeOf(whiteNoise(1 << 16, seed));
    RecordProperty("white_slope_" + std::to_string(seed), std::to_string(s));
    std::printf("white noise seed %u: slope %.3f\n", seed, s);
    EXPECT_NEAR(s, 0.0, 0.15);
    EXPECT_EQ(noiseColour(s), "white");
  }
}

TEST(Spectrum, PinkNoiseHasSlopeMinusOne) {
  for (unsigned seed : {4u, 5u, 6u}) {
    const double s = slopeOf(shapedNoise(1 << 16, -1.0, seed));
    std::printf("pink noise seed %u: slope %.3f\n", seed, s);
    EXPECT_NEAR(s, -1.0, 0.15);
    EXPECT_EQ(noiseColour(s), "pink");
  }
}

TEST(Spectrum, BrownNoiseHasSlopeMinusTwo) {
  for (unsigned seed : {7u, 8u, 9u}) {
    const double integrated = slopeOf(brownNoise(1 << 16, seed));
    const double shaped = slopeOf(shapedNoise(1 << 16, -2.0, seed));
    std::printf("brown noise seed %u: slope %.3f (integrated), %.3f (shaped)\n", seed, integrated, shaped);
    EXPECT_NEAR(integrated, -2.0, 0.15);
    EXPECT_NEAR(shaped, -2.0, 0.15);
    EXPECT_EQ(noiseColour(integrated), "brown");
  }
}

TEST(Spectrum, ParsevalHoldsForWhiteNoise) {
  // one-sided PSD integrates to the variance
  const auto x = whiteNoise(1 << 15, 11);
  const double dt = 1e-3;
  const Spectrum s = welchPsd(x, dt);
  double integral = 0;
  for (double p : s.psd) integral += p * s.df;
  EXPECT_NEAR(integral, variance(x), 0.05 * variance(x));
  EXPECT_NEAR(s.f.back(), 0.5 / dt, 1e-9);
}

TEST(Spectrum, SineShowsUpAtItsFrequency) {
  const double dt = 1e-3, f0 = 50.0;
  std::vector<double> x(1 << 14);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(2 * 3.141592653589793 * f0 * static_cast<double>(i) * dt);
  const Spectrum s = welchPsd(x, dt);
  std::size_t best = 0;
  for (std::size_t k = 1; k < s.psd.size(); ++k)
    if (s.psd[k] > s.psd[best]) best = k;
  EXPECT_NEAR(s.f[best], f0, s.df);
}

TEST(Spectrum, StatedBandIsUsed) {
  const Spectrum s = welchPsd(shapedNoise(1 << 15, -1.0, 3), 1e-4);
  const SlopeFit f = fitSpectralSlope(s, 20.0, 1000.0);
  EXPECT_DOUBLE_EQ(f.fLow, 20.0);
  EXPECT_DOUBLE_EQ(f.fHigh, 1000.0);
  EXPECT_NEAR(f.slope, -1.0, 0.2);
  for (double fb : f.binF) {
    EXPECT_GE(fb, 20.0);
    EXPECT_LE(fb, 1000.0);
  }
}

TEST(Spectrum, BadInputGivesClearErrors) {
  EXPECT_THROW(welchPsd(std::vector<double>(10, 1.0), 1e-4), AnalysisError);
  try {
    welchPsd(std::vector<double>(1000, 2.5), 1e-4);
    FAIL() << "constant series accepted";
  } catch (const AnalysisError& e) {
    EXPECT_NE(std::string(e.what()).find("constant"), std::string::npos) << e.what();
  }
  try {
    welchPsd(std::vector<double>(30, 0.0), 1e-4);
    FAIL() << "short series accepted";
  } catch (const AnalysisError& e) {
    EXPECT_NE(std::string(e.what()).find("too few samples"), std::string::npos) << e.what();
  }
  EXPECT_THROW(welchPsd(whiteNoise(1000, 1), 0.0), AnalysisError);
}

TEST(Spectrum, ColourNames) {
  EXPECT_EQ(noiseColour(0.9), "blue");
  EXPECT_EQ(noiseColour(0.1), "white");
  EXPECT_EQ(noiseColour(-1.1), "pink");
  EXPECT_EQ(noiseColour(-2.0), "brown");
  EXPECT_EQ(noiseColour(-3.0), "black");
}
