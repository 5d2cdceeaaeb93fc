#include "analysis/angle_of_repose.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "analysis/stats.h"

namespace sp::analysis {

namespace {
struct Profile {
  std::vector<double> r, z;            // bin centres and mean surface heights (for the figure)
  std::vector<double> pointR, pointZ;  // the cell maxima at their own r (for the fit)
};

// Surface height per radial bin: each bin is cut into azimuthal cells about
// as long as the bin is wide; the highest grain centre of each cell is the
// surface there, and the bin's height is the mean over its non-empty cells.
// Each cell samples the same surface area whatever r, so the estimate has
// the same depth bias at every radius (a top-k over the whole annulus would
// reach higher where the annulus is longer and flatten the profile).
// Bins and cells are at least 2 and 4 grain spacings wide, so that each cell
// holds several surface grains (a cell smaller than a grain would often hold
// only grains below the surface).
Profile surfaceProfile(const std::vector<double>& r, const std::vector<double>& phi, const std::vector<double>& z,
                       double R, double spacing, const AngleOptions& opt) {
  const double dr = std::max(R / static_cast<double>(std::max<std::size_t>(4, opt.bins)), 2.0 * spacing);
  const std::size_t nb = std::max<std::size_t>(1, static_cast<std::size_t>(R / dr));
  const double cellLen = std::max(dr, 4.0 * spacing);
  std::vector<std::vector<double>> cellMax(nb), cellR(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const double rc = (static_cast<double>(b) + 0.5) * dr;
    const auto cells = std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(2 * std::numbers::pi * rc / cellLen)));
    cellMax[b].assign(cells, -std::numeric_limits<double>::infinity());
    cellR[b].assign(cells, 0.0);
  }
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (r[i] >= R) continue;
    const std::size_t b = std::min(nb - 1, static_cast<std::size_t>(r[i] / dr));
    auto& cells = cellMax[b];
    const double u = (phi[i] + std::numbers::pi) / (2 * std::numbers::pi);
    const std::size_t c = std::min(cells.size() - 1, static_cast<std::size_t>(u * static_cast<double>(cells.size())));
    if (z[i] > cells[c]) {
      cells[c] = z[i];
      cellR[b][c] = r[i];
    }
  }
  Profile p;
  for (std::size_t b = 0; b < nb; ++b) {
    double sum = 0, sumR = 0;
    std::size_t k = 0;
    for (std::size_t c = 0; c < cellMax[b].size(); ++c)
      if (std::isfinite(cellMax[b][c])) {
        sum += cellMax[b][c];
        sumR += cellR[b][c];
        ++k;
        p.pointR.push_back(cellR[b][c]);
        p.pointZ.push_back(cellMax[b][c]);
      }
    if (k < opt.minCells) continue;
    p.r.push_back(sumR / static_cast<double>(k));  // where the surface points are, not the bin centre
    p.z.push_back(sum / static_cast<double>(k));
  }
  return p;
}

LineFit fitFlank(const Profile& p, double R, const AngleOptions& opt) {
  std::vector<double> fr, fz;
  for (std::size_t i = 0; i < p.pointR.size(); ++i)
    if (p.pointR[i] >= opt.innerFraction * R && p.pointR[i] <= opt.outerFraction * R) {
      fr.push_back(p.pointR[i]);
      fz.push_back(p.pointZ[i]);
    }
  if (fr.size() < 3) throw AnalysisError("angle of repose: fewer than 3 surface points on the flank");
  return fitLine(fr, fz);
}

double toDeg(double rad) { return rad * 180.0 / std::numbers::pi; }

// The grains a fit reads: those of opt.region (all when -1 or no regions
// are given) with finite centres. `what` names the fit in the error.
GrainPositions grainsToFit(const GrainPositions& g, const AngleOptions& opt, const char* what) {
  const std::size_t n = g.x.size();
  if (g.y.size() != n || g.z.size() != n || (!g.region.empty() && g.region.size() != n))
    throw AnalysisError(std::string(what) + ": position arrays differ in length");
  GrainPositions kept;
  for (std::size_t i = 0; i < n; ++i) {
    if (opt.region >= 0 && !g.region.empty() && g.region[i] != opt.region) continue;
    if (!std::isfinite(g.x[i]) || !std::isfinite(g.y[i]) || !std::isfinite(g.z[i])) continue;
    kept.x.push_back(g.x[i]);
    kept.y.push_back(g.y[i]);
    kept.z.push_back(g.z[i]);
  }
  return kept;
}
}  // namespace

AngleOfRepose fitAngleOfRepose(const GrainPositions& g, const AngleOptions& opt) {
  const GrainPositions kept = grainsToFit(g, opt, "angle of repose");
  const std::vector<double>& x = kept.x;
  const std::vector<double>& y = kept.y;
  const std::vector<double>& z = kept.z;
  if (x.size() < opt.minGrains)
    throw AnalysisError("angle of repose: only " + std::to_string(x.size()) + " pile grains, need at least " +
                        std::to_string(opt.minGrains));
  AngleOfRepose a;
  a.grains = x.size();
  a.apexX = median(x);
  a.apexY = median(y);
  std::vector<double> r(x.size()), phi(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    r[i] = std::hypot(x[i] - a.apexX, y[i] - a.apexY);
    phi[i] = std::atan2(y[i] - a.apexY, x[i] - a.apexX);
  }
  std::vector<double> rs = r;
  std::sort(rs.begin(), rs.end());
  double R = quantileSorted(rs, opt.radiusQuantile);
  if (!(R > 0)) throw AnalysisError("angle of repose: the pile has no horizontal extent");
  a.height = *std::max_element(z.begin(), z.end());
  // mean grain spacing: the cube root of the cone's volume per grain (the
  // 99th percentile of z as its height, so a bouncing grain does not count)
  std::vector<double> zs = z;
  std::sort(zs.begin(), zs.end());
  const double h99 = std::max(quantileSorted(zs, 0.99), 1e-12);
  a.grainSpacing = std::cbrt(std::numbers::pi * R * R * h99 / 3.0 / static_cast<double>(x.size()));
  // Fit, then put the flank window on the foot of the fitted cone and refit
  // (the radius quantile underestimates the foot of a cone's volume).
  Profile p;
  LineFit f;
  for (int pass = 0; pass < 3; ++pass) {
    p = surfaceProfile(r, phi, z, R, a.grainSpacing, opt);
    f = fitFlank(p, R, opt);
    const double foot = f.slope < 0 ? -f.intercept / f.slope : 0.0;
    if (!(foot > 0) || std::abs(foot - R) < 1e-3 * R) break;
    R = std::min(foot, rs.back());
  }
  a.radius = R;
  a.profileR = p.r;
  a.profileZ = p.z;
  a.slope = f.slope;
  a.intercept = f.intercept;
  a.fitRMin = opt.innerFraction * R;
  a.fitRMax = opt.outerFraction * R;
  a.angleDeg = toDeg(std::atan(-f.slope));
  a.stdErrDeg = toDeg(f.slopeStdErr / (1.0 + f.slope * f.slope));
  std::vector<double> ok;
  const std::size_t ns = std::max<std::size_t>(1, opt.sectors);
  for (std::size_t s = 0; s < ns; ++s) {
    const double lo = -std::numbers::pi + 2 * std::numbers::pi * static_cast<double>(s) / static_cast<double>(ns);
    const double hi = lo + 2 * std::numbers::pi / static_cast<double>(ns);
    std::vector<double> sr, sp, sz;
    for (std::size_t i = 0; i < r.size(); ++i)
      if (phi[i] >= lo && phi[i] < hi) {
        sr.push_back(r[i]);
        sp.push_back(phi[i]);
        sz.push_back(z[i]);
      }
    double ang = std::numeric_limits<double>::quiet_NaN();
    try {
      const LineFit sf = fitFlank(surfaceProfile(sr, sp, sz, R, a.grainSpacing, opt), R, opt);
      ang = toDeg(std::atan(-sf.slope));
      ok.push_back(ang);
    } catch (const AnalysisError&) {
    }
    a.sectorAnglesDeg.push_back(ang);
  }
  a.sectorSpreadDeg = ok.size() >= 2 ? std::sqrt(variance(ok)) : 0.0;
  return a;
}

std::vector<double> wedgeAnglesDeg(const GrainPositions& g, const AngleOfRepose& geometry, std::size_t n, double widthRad,
                                   const AngleOptions& opt) {
  const GrainPositions kept = grainsToFit(g, opt, "wedge angles");
  const std::vector<double>& z = kept.z;
  std::vector<double> r, phi;
  for (std::size_t i = 0; i < z.size(); ++i) {
    r.push_back(std::hypot(kept.x[i] - geometry.apexX, kept.y[i] - geometry.apexY));
    phi.push_back(std::atan2(kept.y[i] - geometry.apexY, kept.x[i] - geometry.apexX));
  }
  std::vector<double> angles(n, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t w = 0; w < n; ++w) {
    const double centre = -std::numbers::pi + 2 * std::numbers::pi * static_cast<double>(w) / static_cast<double>(n);
    std::vector<double> wr, wp, wz;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double off = std::remainder(phi[i] - centre, 2 * std::numbers::pi);  // -pi .. pi
      if (std::abs(off) >= 0.5 * widthRad) continue;
      wr.push_back(r[i]);
      wp.push_back(phi[i]);
      wz.push_back(z[i]);
    }
    try {
      const LineFit f = fitFlank(surfaceProfile(wr, wp, wz, geometry.radius, geometry.grainSpacing, opt), geometry.radius, opt);
      angles[w] = toDeg(std::atan(-f.slope));
    } catch (const AnalysisError&) {
    }
  }
  return angles;
}

}  // namespace sp::analysis
