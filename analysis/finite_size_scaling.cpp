#include "analysis/finite_size_scaling.h"

#include <algorithm>
#include <cmath>

#include "analysis/power_law_fit.h"

namespace sp::analysis {

namespace {
struct Prepared {
  std::vector<std::vector<double>> lnq;  // [curve][level]
  std::vector<double> lnEp;
  double pLow = 0, pHigh = 0;
};

std::vector<double> positiveSorted(const std::vector<double>& x) {
  std::vector<double> s;
  for (double v : x)
    if (std::isfinite(v) && v > 0) s.push_back(v);
  std::sort(s.begin(), s.end());
  return s;
}

Prepared prepare(const std::vector<std::vector<double>>& sortedSamples, const std::vector<double>& ep,
                 const CollapseOptions& opt) {
  Prepared p;
  std::size_t nMin = SIZE_MAX;
  for (const auto& s : sortedSamples) nMin = std::min(nMin, s.size());
  p.pLow = std::max(opt.pLow, 10.0 / static_cast<double>(nMin));
  p.pHigh = opt.pHigh;
  if (!(p.pHigh > p.pLow)) throw AnalysisError("finite-size scaling: too few samples per period for the probability levels");
  const std::size_t K = std::max<std::size_t>(2, opt.levels);
  for (std::size_t i = 0; i < sortedSamples.size(); ++i) {
    std::vector<double> row(K);
    for (std::size_t k = 0; k < K; ++k) {
      const double P = p.pLow * std::pow(p.pHigh / p.pLow, static_cast<double>(k) / static_cast<double>(K - 1));
      row[k] = std::log(quantileSorted(sortedSamples[i], 1.0 - P));
    }
    p.lnq.push_back(std::move(row));
    p.lnEp.push_back(std::log(ep[i]));
  }
  return p;
}

double spread(const Prepared& p, double D) {
  const std::size_t n = p.lnq.size(), K = p.lnq.front().size();
  double total = 0;
  for (std::size_t k = 0; k < K; ++k) {
    double m = 0;
    for (std::size_t i = 0; i < n; ++i) m += p.lnq[i][k] - D * p.lnEp[i];
    m /= static_cast<double>(n);
    double v = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = p.lnq[i][k] - D * p.lnEp[i] - m;
      v += d * d;
    }
    total += v / static_cast<double>(n);
  }
  return total / static_cast<double>(K);
}

double bestD(const Prepared& p) {
  const std::size_t n = p.lnq.size(), K = p.lnq.front().size();
  double lm = 0;
  for (double l : p.lnEp) lm += l;
  lm /= static_cast<double>(n);
  double sll = 0;
  for (double l : p.lnEp) sll += (l - lm) * (l - lm);
  if (sll <= 0) throw AnalysisError("finite-size scaling: all periods have the same E_p, D is undetermined");
  double sxl = 0;
  for (std::size_t k = 0; k < K; ++k) {
    double xm = 0;
    for (std::size_t i = 0; i < n; ++i) xm += p.lnq[i][k];
    xm /= static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) sxl += (p.lnq[i][k] - xm) * (p.lnEp[i] - lm);
  }
  return sxl / (static_cast<double>(K) * sll);
}

void usable(const std::vector<CollapseCurve>& curves, const CollapseOptions& opt, std::vector<std::vector<double>>& sorted,
            std::vector<double>& ep, std::vector<const CollapseCurve*>& used) {
  for (const auto& c : curves) {
    if (!(c.ep > 0) || !std::isfinite(c.ep)) continue;
    auto s = positiveSorted(c.samples);
    if (s.size() < opt.minSamples || s.front() == s.back()) continue;
    sorted.push_back(std::move(s));
    ep.push_back(c.ep);
    used.push_back(&c);
  }
  if (sorted.size() < 2)
    throw AnalysisError("finite-size scaling: needs at least 2 periods with " + std::to_string(opt.minSamples) +
                        " positive, non-constant samples and E_p > 0; got " + std::to_string(sorted.size()));
}
}  // namespace

double collapseSpread(const std::vector<CollapseCurve>& curves, double D, const CollapseOptions& opt) {
  std::vector<std::vector<double>> sorted;
  std::vector<double> ep;
  std::vector<const CollapseCurve*> used;
  usable(curves, opt, sorted, ep, used);
  return spread(prepare(sorted, ep, opt), D);
}

CollapseFit fitCollapse(const std::vector<CollapseCurve>& curves, const CollapseOptions& opt) {
  std::vector<std::vector<double>> sorted;
  std::vector<double> ep;
  std::vector<const CollapseCurve*> used;
  usable(curves, opt, sorted, ep, used);
  const Prepared p = prepare(sorted, ep, opt);
  CollapseFit r;
  r.curves = sorted.size();
  r.D = bestD(p);
  r.spreadAtD = spread(p, r.D);
  r.spreadAtZero = spread(p, 0.0);
  r.pLowUsed = p.pLow;
  r.pHighUsed = p.pHigh;
  std::vector<double> ds;
  std::uint64_t state = opt.seed;
  for (std::size_t b = 0; b < opt.bootstrap; ++b) {
    std::vector<std::vector<double>> rs;
    for (const auto* c : used) {
      std::vector<double> pos;
      for (double v : c->samples)
        if (std::isfinite(v) && v > 0) pos.push_back(v);
      auto x = blockResample(pos, opt.blockLength, state);
      std::sort(x.begin(), x.end());
      rs.push_back(std::move(x));
    }
    try {
      ds.push_back(bestD(prepare(rs, ep, opt)));
    } catch (const AnalysisError&) {
    }
  }
  r.bootstrapReplicates = ds.size();
  if (ds.size() >= 2) {
    r.dCI = percentileInterval(ds, opt.confidence);
    r.dStdErr = std::sqrt(variance(ds));
  } else {
    r.dCI = {r.D, r.D};
  }
  return r;
}

}  // namespace sp::analysis
