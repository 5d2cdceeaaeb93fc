#include "analysis/pile_compare.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "analysis/angle_of_repose.h"

namespace sp::analysis {
namespace {

constexpr int kSectors = 8;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool inPile(const PileOutcome& o, std::size_t i) { return o.region.empty() || o.region[i] == 2; }

double radiusOf(const PileOutcome& o, std::size_t i) { return std::hypot(o.x[i] - o.axisX, o.y[i] - o.axisY); }

double relative(double a, double ref) {
  if (!std::isfinite(a) || !std::isfinite(ref)) return kNaN;
  if (ref == 0) return a == 0 ? 0.0 : kNaN;
  return std::abs(a - ref) / std::abs(ref);
}

}  // namespace

void surfaceProfile(const PileOutcome& o, double binWidthM, double maxRadiusM, std::vector<double>& r,
                    std::vector<double>& h) {
  const std::size_t bins = std::max<std::size_t>(1, std::size_t(std::ceil(maxRadiusM / binWidthM)));
  std::vector<double> top(bins * kSectors, 0.0);
  for (std::size_t i = 0; i < o.x.size(); ++i) {
    if (!inPile(o, i)) continue;
    const double ri = radiusOf(o, i);
    const std::size_t b = std::size_t(ri / binWidthM);
    if (b >= bins) continue;
    double phi = std::atan2(o.y[i] - o.axisY, o.x[i] - o.axisX) + std::numbers::pi;  // 0..2 pi
    const int sector = std::min(kSectors - 1, int(phi / (2 * std::numbers::pi) * kSectors));
    double& t = top[b * kSectors + std::size_t(sector)];
    t = std::max(t, o.z[i]);
  }
  r.assign(bins, 0.0);
  h.assign(bins, 0.0);
  for (std::size_t b = 0; b < bins; ++b) {
    r[b] = (double(b) + 0.5) * binWidthM;
    double sum = 0;
    for (int k = 0; k < kSectors; ++k) sum += top[b * kSectors + std::size_t(k)];
    h[b] = sum / kSectors;
  }
}

double comparisonRadius(const PileOutcome& a, const PileOutcome& b) {
  const auto quantileRadius = [](const PileOutcome& o) {
    std::vector<double> r;
    for (std::size_t i = 0; i < o.x.size(); ++i)
      if (inPile(o, i)) r.push_back(radiusOf(o, i));
    if (r.empty()) return 0.0;
    std::sort(r.begin(), r.end());
    return r[std::min(r.size() - 1, std::size_t(0.98 * double(r.size())))];
  };
  return std::max(quantileRadius(a), quantileRadius(b)) + 4 * std::max(a.grainSizeM, b.grainSizeM);
}

PileMetrics measurePile(const PileOutcome& o, double maxRadiusM) {
  PileMetrics m;
  m.grains = o.x.size();
  for (std::size_t i = 0; i < o.x.size(); ++i) {
    const double mass = o.mass.empty() ? o.massKg : o.mass[i];
    m.potentialEnergyJ += mass * o.gravityMps2 * o.z[i];
  }
  if (maxRadiusM <= 0) maxRadiusM = comparisonRadius(o, o);
  surfaceProfile(o, 2 * o.grainSizeM, maxRadiusM, m.profileR, m.profileH);
  for (double hb : m.profileH) m.pileHeightM = std::max(m.pileHeightM, hb);

  GrainPositions g{o.x, o.y, o.z, o.region};
  AngleOptions opt;
  opt.region = o.region.empty() ? -1 : 2;
  try {
    m.angleOfReposeDeg = fitAngleOfRepose(g, opt).angleDeg;
  } catch (const std::exception&) {
    m.angleOfReposeDeg = kNaN;
  }

  double sum = 0, sum2 = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < o.timeS.size() && k < o.kineticPileJ.size(); ++k) {
    if (o.timeS[k] < o.pourStartS) continue;
    sum += o.kineticPileJ[k];
    sum2 += o.kineticPileJ[k] * o.kineticPileJ[k];
    ++n;
  }
  if (n > 0) {
    m.meanPileKineticJ = sum / double(n);
    m.stdPileKineticJ = std::sqrt(std::max(0.0, sum2 / double(n) - m.meanPileKineticJ * m.meanPileKineticJ));
  }
  m.halfDischargeTimeS = kNaN;
  if (!o.funnelGrains.empty() && o.funnelGrains.front() > 0) {
    const double half = 0.5 * o.funnelGrains.front();
    for (std::size_t k = 0; k < o.funnelGrains.size() && k < o.timeS.size(); ++k)
      if (o.funnelGrains[k] <= half) {
        m.halfDischargeTimeS = o.timeS[k];
        break;
      }
  }
  return m;
}

PileErrors comparePiles(const PileMetrics& run, const PileMetrics& ref, double pourStartS) {
  PileErrors e;
  e.angleOfReposeDeg = std::abs(run.angleOfReposeDeg - ref.angleOfReposeDeg);
  double sq = 0;
  const std::size_t bins = std::min(run.profileH.size(), ref.profileH.size());
  for (std::size_t b = 0; b < bins; ++b) sq += (run.profileH[b] - ref.profileH[b]) * (run.profileH[b] - ref.profileH[b]);
  e.profileRms = bins > 0 && ref.pileHeightM > 0 && run.profileH.size() == ref.profileH.size()
                     ? std::sqrt(sq / double(bins)) / ref.pileHeightM
                     : kNaN;
  e.potentialEnergyRel = relative(run.potentialEnergyJ, ref.potentialEnergyJ);
  e.meanPileKineticRel = relative(run.meanPileKineticJ, ref.meanPileKineticJ);
  e.stdPileKineticRel = relative(run.stdPileKineticJ, ref.stdPileKineticJ);
  e.halfDischargeTimeRel = std::isfinite(run.halfDischargeTimeS) && std::isfinite(ref.halfDischargeTimeS)
                               ? std::abs(run.halfDischargeTimeS - ref.halfDischargeTimeS) /
                                     std::max(1e-12, ref.halfDischargeTimeS - pourStartS)
                               : (std::isnan(run.halfDischargeTimeS) && std::isnan(ref.halfDischargeTimeS) ? 0.0 : kNaN);
  return e;
}

}  // namespace sp::analysis
