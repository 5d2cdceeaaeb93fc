#pragma once
// Power spectral density by Welch's method (FFTW): each segment linearly
// detrended and Hann-windowed, 50 % overlap by default, one-sided, in
// units of x^2 / Hz. The log-log slope is fitted over a stated band on
// log-spaced bin averages (each decade weighs the same) and named:
// white ≈ 0, pink ≈ -1, brown ≈ -2.
#include <cstddef>
#include <string>
#include <span>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct SpectrumOptions {
  std::size_t segmentLength = 0;  // 0: the largest power of 2 <= n / 8 (at least 64)
  double overlap = 0.5;
};

struct Spectrum {
  std::vector<double> f, psd;  // f[0] = 0 (DC) ... Nyquist
  double df = 0;
  std::size_t segmentLength = 0, segments = 0;
};

// Throws AnalysisError with fewer than 64 samples, a non-positive dt, or a
// constant series (nothing to analyse).
Spectrum welchPsd(std::span<const double> x, double dt, const SpectrumOptions& opt = {});

struct SlopeFit {
  double slope = 0, stdErr = 0, r2 = 0;
  double fLow = 0, fHigh = 0;  // the band actually used (Hz)
  std::size_t bins = 0;        // log bins in the fit
  std::string colour;          // blue / white / pink / brown / black
  std::vector<double> binF, binPsd;  // the binned spectrum that was fitted
};

// Band defaults (fLow = fHigh = 0): from 4 df to half the Nyquist frequency.
SlopeFit fitSpectralSlope(const Spectrum& s, double fLow = 0, double fHigh = 0, std::size_t logBins = 30);

// > 0.5 blue, [-0.5, 0.5] white, [-1.5, -0.5) pink, [-2.5, -1.5) brown, below black.
std::string noiseColour(double slope);

}  // namespace sp::analysis
