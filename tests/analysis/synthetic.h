#pragma once
// Synthetic signals and samples with known answers, for the analysis tests.
#include <fftw3.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

namespace sp::analysis::test {

// Gaussian noise with PSD ∝ f^slope, by spectral shaping (random Gaussian
// Fourier coefficients scaled by f^(slope/2), inverse real FFT).
inline std::vector<double> shapedNoise(std::size_t n, double slope, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const std::size_t nf = n / 2 + 1;
  fftw_complex* spec = fftw_alloc_complex(nf);
  double* out = fftw_alloc_real(n);
  fftw_plan plan = fftw_plan_dft_c2r_1d(static_cast<int>(n), spec, out, FFTW_ESTIMATE);
  spec[0][0] = spec[0][1] = 0;
  for (std::size_t k = 1; k < nf; ++k) {
    const double a = std::pow(static_cast<double>(k), slope / 2.0);
    spec[k][0] = a * g(rng);
    spec[k][1] = a * g(rng);
  }
  fftw_execute(plan);
  std::vector<double> x(out, out + n);
  fftw_destroy_plan(plan);
  fftw_free(spec);
  fftw_free(out);
  return x;
}

inline std::vector<double> whiteNoise(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = g(rng);
  return x;
}

// A random walk: integrated white noise, PSD ∝ f^-2.
inline std::vector<double> brownNoise(std::size_t n, unsigned seed) {
  auto x = whiteNoise(n, seed);
  for (std::size_t i = 1; i < n; ++i) x[i] += x[i - 1];
  return x;
}

// Pareto with pdf ∝ x^-alpha above xmin (inverse CDF).
inline std::vector<double> paretoSamples(std::size_t n, double alpha, double xmin, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = xmin * std::pow(1.0 - u(rng), -1.0 / (alpha - 1.0));
  return x;
}

// Upper-truncated Pareto with ccdf ((x/m)^-b - (M/m)^-b)/(1 - (M/m)^-b).
inline std::vector<double> truncatedParetoSamples(std::size_t n, double b, double m, double M, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> x(n);
  const double r = std::pow(M / m, -b);
  for (double& v : x) {
    // P = ccdf(x) uniform in (0,1): (x/m)^-b = r + P (1 - r)
    const double P = u(rng);
    v = std::abs(b) < 1e-12 ? m * std::pow(M / m, 1.0 - P) : m * std::pow(r + P * (1.0 - r), -1.0 / b);
  }
  return x;
}

}  // namespace sp::analysis::test
