#pragma once
// Angle of repose of the final pile, fitted to its surface profile.
// The apex axis is the median (x, y) of the pile grains; grains are binned
// by their distance r from it, and each radial bin into azimuthal cells about
// as long as the bin is wide (bins at least 2, cells 4 grain spacings); the surface height of a bin is the mean over
// its cells of the highest grain centre in the cell. A line z = h - tan(theta) r
// is fitted to those cell maxima (each at its own r) over the flank (innerFraction..outerFraction of the pile radius),
// which leaves out the rounded apex and the foot. The radius starts as the
// radiusQuantile of r and is then moved to the foot of the fitted cone
// (where the line meets z = 0) and the fit repeated.
// The same fit in azimuthal sectors gives the spread around the pile.
#include <cstddef>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct GrainPositions {
  std::vector<double> x, y, z;  // grain centres (m)
  std::vector<int> region;      // 0 funnel, 1 stream, 2 pile (may be empty: all used)
};

struct AngleOptions {
  int region = 2;                 // grains of this region only (-1: all)
  std::size_t bins = 30;
  double innerFraction = 0.15, outerFraction = 0.85;
  double radiusQuantile = 0.98;
  std::size_t minCells = 1;       // non-empty cells a bin needs
  std::size_t sectors = 8;
  std::size_t minGrains = 50;
};

struct AngleOfRepose {
  double angleDeg = 0, stdErrDeg = 0;
  double sectorSpreadDeg = 0;           // standard deviation over sectors
  std::vector<double> sectorAnglesDeg;  // NaN where a sector had too few bins
  double apexX = 0, apexY = 0, height = 0, radius = 0;
  double grainSpacing = 0;              // (volume / grains)^(1/3), sets the least bin and cell size
  double slope = 0, intercept = 0;      // z = intercept + slope * r
  double fitRMin = 0, fitRMax = 0;
  std::vector<double> profileR, profileZ;  // surface profile: per radial bin, mean r and z of its cell maxima
  std::size_t grains = 0;
};

// Throws AnalysisError with fewer than minGrains grains in the region or a
// profile too short to fit.
AngleOfRepose fitAngleOfRepose(const GrainPositions& g, const AngleOptions& opt = {});

// The flank's angle in n azimuthal wedges about the axis of a given fit,
// with its foot radius and grain spacing: two frames measured with one
// geometry share their surface cells, so their difference is where the
// surface itself changed, not the wander of the axis or the foot. Wedge w is
// centred at azimuth -pi + 2 pi w / n and widthRad wide; NaN where a wedge
// has fewer than 3 surface points on the flank.
std::vector<double> wedgeAnglesDeg(const GrainPositions& g, const AngleOfRepose& geometry, std::size_t n, double widthRad,
                                   const AngleOptions& opt = {});

}  // namespace sp::analysis
