#include "analysis/spectrum.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <numbers>

#include "analysis/stats.h"

namespace sp::analysis {

namespace {
// The FFTW planner is not thread-safe; planning happens under this lock.
std::mutex& plannerMutex() {
  static std::mutex m;
  return m;
}
}  // namespace

Spectrum welchPsd(std::span<const double> x, double dt, const SpectrumOptions& opt) {
  const std::size_t n = x.size();
  if (!(dt > 0)) throw AnalysisError("spectrum: the sampling interval must be positive");
  if (n < 64) throw AnalysisError("spectrum: too few samples (" + std::to_string(n) + ", need at least 64)");
  if (isConstant(x)) throw AnalysisError("spectrum: the series is constant, it has no spectrum to fit");
  std::size_t L = opt.segmentLength;
  if (L == 0) {
    L = 64;
    while (L * 2 <= n / 8) L *= 2;
  }
  L = std::min(L, n);
  const double ov = std::clamp(opt.overlap, 0.0, 0.9);
  const auto step = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(static_cast<double>(L) * (1.0 - ov))));
  std::vector<double> w(L);
  double w2 = 0;
  for (std::size_t i = 0; i < L; ++i) {
    w[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(L));
    w2 += w[i] * w[i];
  }
  const std::size_t nf = L / 2 + 1;
  double* in = fftw_alloc_real(L);
  fftw_complex* out = fftw_alloc_complex(nf);
  fftw_plan plan;
  {
    std::lock_guard<std::mutex> lock(plannerMutex());
    plan = fftw_plan_dft_r2c_1d(static_cast<int>(L), in, out, FFTW_ESTIMATE);
  }
  Spectrum s;
  s.segmentLength = L;
  s.df = 1.0 / (static_cast<double>(L) * dt);
  s.psd.assign(nf, 0.0);
  // linear detrend basis: t centred
  const double tm = 0.5 * static_cast<double>(L - 1);
  double stt = 0;
  for (std::size_t i = 0; i < L; ++i) stt += (static_cast<double>(i) - tm) * (static_cast<double>(i) - tm);
  for (std::size_t start = 0; start + L <= n; start += step) {
    double m = 0, sxt = 0;
    for (std::size_t i = 0; i < L; ++i) m += x[start + i];
    m /= static_cast<double>(L);
    for (std::size_t i = 0; i < L; ++i) sxt += (x[start + i] - m) * (static_cast<double>(i) - tm);
    const double slope = stt > 0 ? sxt / stt : 0.0;
    for (std::size_t i = 0; i < L; ++i) in[i] = (x[start + i] - m - slope * (static_cast<double>(i) - tm)) * w[i];
    fftw_execute(plan);
    for (std::size_t k = 0; k < nf; ++k) s.psd[k] += out[k][0] * out[k][0] + out[k][1] * out[k][1];
    ++s.segments;
  }
  {
    std::lock_guard<std::mutex> lock(plannerMutex());
    fftw_destroy_plan(plan);
  }
  fftw_free(in);
  fftw_free(out);
  const double norm = dt / (w2 * static_cast<double>(s.segments));
  s.f.resize(nf);
  for (std::size_t k = 0; k < nf; ++k) {
    s.f[k] = static_cast<double>(k) * s.df;
    const bool edge = k == 0 || (L % 2 == 0 && k == nf - 1);
    s.psd[k] *= norm * (edge ? 1.0 : 2.0);
  }
  return s;
}

std::string noiseColour(double slope) {
  if (slope > 0.5) return "blue";
  if (slope >= -0.5) return "white";
  if (slope >= -1.5) return "pink";
  if (slope >= -2.5) return "brown";
  return "black";
}

SlopeFit fitSpectralSlope(const Spectrum& s, double fLow, double fHigh, std::size_t logBins) {
  if (s.f.size() < 8) throw AnalysisError("spectral slope: spectrum has too few frequencies");
  const double fNyq = s.f.back();
  if (fLow <= 0) fLow = 4 * s.df;
  if (fHigh <= 0) fHigh = 0.5 * fNyq;
  fLow = std::max(fLow, s.df);
  fHigh = std::min(fHigh, fNyq);
  if (!(fHigh > fLow * 1.5)) throw AnalysisError("spectral slope: the band is empty or too narrow");
  SlopeFit r;
  r.fLow = fLow;
  r.fHigh = fHigh;
  logBins = std::max<std::size_t>(3, logBins);
  const double lo = std::log10(fLow), hi = std::log10(fHigh);
  std::vector<double> lx, ly;
  for (std::size_t b = 0; b < logBins; ++b) {
    const double a = std::pow(10.0, lo + (hi - lo) * static_cast<double>(b) / static_cast<double>(logBins));
    const double c = std::pow(10.0, lo + (hi - lo) * static_cast<double>(b + 1) / static_cast<double>(logBins));
    double sf = 0, sp = 0;
    std::size_t cnt = 0;
    for (std::size_t k = 1; k < s.f.size(); ++k) {
      const bool last = b + 1 == logBins;
      if (s.f[k] < a || s.f[k] > c || (s.f[k] == c && !last)) continue;
      if (!(s.psd[k] > 0)) continue;
      sf += std::log10(s.f[k]);
      sp += std::log10(s.psd[k]);
      ++cnt;
    }
    if (cnt == 0) continue;
    lx.push_back(sf / static_cast<double>(cnt));
    ly.push_back(sp / static_cast<double>(cnt));
  }
  if (lx.size() < 3) throw AnalysisError("spectral slope: fewer than 3 non-empty bins in the band");
  const LineFit f = fitLine(lx, ly);
  r.slope = f.slope;
  r.stdErr = f.slopeStdErr;
  r.r2 = f.r2;
  r.bins = lx.size();
  r.colour = noiseColour(r.slope);
  for (std::size_t i = 0; i < lx.size(); ++i) {
    r.binF.push_back(std::pow(10.0, lx[i]));
    r.binPsd.push_back(std::pow(10.0, ly[i]));
  }
  return r;
}

}  // namespace sp::analysis
