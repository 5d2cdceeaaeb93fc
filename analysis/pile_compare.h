#pragma once
// Error measures of a poured (or settled) pile against a reference run
// (docs/speed-vs-error.md). Trajectories of a granular pour are chaotic: two
// runs that differ in the last bit part ways within milliseconds, so a run is
// compared with its reference by what survives that divergence — the shape
// of the final pile (height profile, angle of repose), its potential energy,
// and the statistics of the pile kinetic-energy series and of the discharge.
#include <cstddef>
#include <string>
#include <vector>

namespace sp::analysis {

/// What a run leaves behind, as plain arrays (SI units).
struct PileOutcome {
  std::vector<double> x, y, z;      // final grain centres [m]
  std::vector<int> region;          // 0 funnel, 1 stream, 2 pile (empty: all count as pile)
  std::vector<double> mass;         // per grain [kg] (empty: all grains weigh massKg)
  double massKg = 0;
  double gravityMps2 = 9.81;        // |g|
  double axisX = 0, axisY = 0;      // funnel axis: the profile is taken about it [m]
  double grainSizeM = 0;            // sets the profile bins (2 grain sizes wide)
  // energy series, one entry per sample
  std::vector<double> timeS, kineticPileJ, funnelGrains;
  double pourStartS = 0;            // gate opening: KE statistics start here
};

struct PileMetrics {
  double angleOfReposeDeg = 0;      // NaN when the pile is too small to fit
  double potentialEnergyJ = 0;      // sum m g z of all grains still in the domain
  double pileHeightM = 0;           // highest profile value
  std::vector<double> profileR, profileH;  // radial surface profile about the axis
  double meanPileKineticJ = 0, stdPileKineticJ = 0;  // over [pourStartS, end]
  double halfDischargeTimeS = 0;    // when half of the grains initially in the funnel had left it (NaN: never)
  std::size_t grains = 0;
};

/// Differences from the reference (absolute or relative, as named).
struct PileErrors {
  double angleOfReposeDeg = 0;      // |theta - theta_ref| [deg]
  double profileRms = 0;            // RMS over bins of (h - h_ref) / max h_ref [-]
  double potentialEnergyRel = 0;    // |E_p - E_p,ref| / E_p,ref [-]
  double meanPileKineticRel = 0;    // |<E_k> - <E_k>_ref| / <E_k>_ref [-]
  double stdPileKineticRel = 0;     // same for the standard deviation [-]
  double halfDischargeTimeRel = 0;  // |t_1/2 - t_1/2,ref| / (t_1/2,ref - pourStart) [-]
};

/// The profile bins are shared by a run and its reference: binWidthM wide,
/// out to maxRadiusM. h of a bin is the mean, over 8 azimuthal sectors, of the
/// highest grain centre in (bin, sector) — 0 where a cell is empty.
void surfaceProfile(const PileOutcome& o, double binWidthM, double maxRadiusM, std::vector<double>& r,
                    std::vector<double>& h);

/// Metrics of one outcome; the profile extends to maxRadiusM (0: this pile's
/// 98th-percentile grain radius plus two bins).
PileMetrics measurePile(const PileOutcome& o, double maxRadiusM = 0);

/// The radius both profiles of a comparison should use.
double comparisonRadius(const PileOutcome& a, const PileOutcome& b);

PileErrors comparePiles(const PileMetrics& run, const PileMetrics& reference, double pourStartS);

}  // namespace sp::analysis
