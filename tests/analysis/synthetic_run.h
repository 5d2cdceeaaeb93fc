#pragma once
// A synthetic run folder with the solver's file formats (design.md section 3):
// energy.csv with a linear decrease of potential energy during the pour and a
// bursty pile kinetic energy, and final_grains.csv with a cone of known angle.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string>

#include "synthetic.h"

namespace sp::analysis::test {

struct SyntheticRun {
  double dt = 1e-4, duration = 1.0, pourStart = 0.05, pourEnd = 0.85;
  double angleDeg = 34.0;
  bool constantPile = false;
  // E_p = 0 at t = 0 and rising linearly over the pour (a continuous fill)
  bool risingPotential = false;
  // energy.csv's potential_pile (the pile grains' own E_p, growing with the
  // pile: p0 * frac * 0.8); false: no such column (an older folder)
  bool pilePotential = false;
  // energy.csv's kinetic_flank (the avalanche signal): flankScale * the
  // pile's bursts, plus landing spikes of flankLandingJ every 10 ms in the
  // pile column only (the impact zone); 0: no such column (an older folder)
  double flankScale = 0, flankLandingJ = 0;
  // the pile's bursts (probability per sample of one starting) and its
  // agitation noise (relative); both 0: a smooth ramp with no excursion
  double burstProbability = 0.004, noiseScale = 0.2;
  unsigned seed = 1;
};

inline void writeEnergyCsv(const std::filesystem::path& file, const SyntheticRun& c) {
  std::ofstream out(file);
  out.precision(17);
  out << "time,potential,kinetic,kinetic_pile_x,kinetic_pile_y,kinetic_pile_z,kinetic_stream_x,kinetic_stream_y,"
         "kinetic_stream_z,rotational_x,rotational_y,rotational_z,grains_funnel,grains_stream,grains_pile,"
         "max_overlap_ratio"
      << (c.flankScale > 0 ? ",kinetic_flank" : "") << (c.pilePotential ? ",potential_pile\n" : "\n");
  const auto n = static_cast<std::size_t>(std::llround(c.duration / c.dt)) + 1;
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const auto pink = shapedNoise(8192, -1.0, c.seed + 5);
  const double n0 = 2000, p0 = 4e-3;
  // pile kinetic energy: a floor of agitation plus avalanches whose rate and
  // size grow with the pile, each a fast rise and exponential decay
  std::vector<double> ek(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * c.dt;
    const double frac = std::clamp((t - c.pourStart) / (c.pourEnd - c.pourStart), 0.0, 1.0);
    ek[i] += 2e-8 * (1 + frac) * (1 + c.noiseScale * std::abs(g(rng)));
    if (t > c.pourStart && t < c.pourEnd + 0.05 && u(rng) < c.burstProbability) {
      const double size = 1e-7 * (0.3 + frac) * std::pow(1 - u(rng), -1.0 / 0.8);
      const double tau = 2e-3 * (0.5 + u(rng));
      for (std::size_t k = i; k < n && k < i + 400; ++k) {
        const double s = static_cast<double>(k - i) * c.dt;
        ek[k] += size * (1 - std::exp(-s / 2e-4)) * std::exp(-s / tau);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * c.dt;
    const double frac = std::clamp((t - c.pourStart) / (c.pourEnd - c.pourStart), 0.0, 1.0);
    const double funnel = std::round(n0 * (1 - frac));
    const bool pouring = t > c.pourStart && t < c.pourEnd;
    const double stream = pouring ? 30.0 : 0.0;
    const double pile = n0 - funnel - stream > 0 ? n0 - funnel - stream : 0.0;
    const double potential = c.risingPotential ? p0 * frac : p0 * (1 - 0.7 * frac);
    const double flank = c.flankScale * (c.constantPile ? 1e-7 : ek[i]);
    const bool landing = c.flankLandingJ > 0 && i % 100 == 50 && pouring;
    const double e = (c.constantPile ? 1e-7 : ek[i]) + (landing ? c.flankLandingJ : 0.0);
    const double sx = pouring ? 1e-6 * (1 + 0.1 * g(rng)) : 0.0;
    const double sy = pouring ? 1e-6 * (1 + 0.1 * g(rng)) : 0.0;
    const double sz = pouring ? 5e-6 * (1 + 0.1 * g(rng)) : 0.0;
    const double rot = 1e-8 * (3 + pink[i % pink.size()]);
    const double kin = e + sx + sy + sz;
    out << t << ',' << potential << ',' << kin << ',' << 0.4 * e << ',' << 0.4 * e << ',' << 0.2 * e << ',' << sx << ','
        << sy << ',' << sz << ',' << rot << ',' << 0.9 * rot << ',' << 1.1 * rot << ',' << funnel << ',' << stream << ','
        << pile << ',' << 0.01;
    if (c.flankScale > 0) out << ',' << flank;
    if (c.pilePotential) out << ',' << 0.8 * p0 * std::max(frac, 1e-3);
    out << '\n';
  }
}

inline void writeFinalGrainsCsv(const std::filesystem::path& file, const SyntheticRun& c) {
  std::ofstream out(file);
  out << "grain_id,x,y,z,layer,region\n";
  const double d = 250e-6, R = 0.008, t = std::tan(c.angleDeg * std::numbers::pi / 180.0), h = R * t;
  std::mt19937_64 rng(c.seed + 99);
  std::uniform_real_distribution<double> jit(-0.25 * d, 0.25 * d);
  long id = 0;
  for (double z = 0.5 * d; z < h; z += d)
    for (double x = -R; x <= R; x += d)
      for (double y = -R; y <= R; y += d) {
        const double px = x + jit(rng), py = y + jit(rng), pz = z + jit(rng);
        if (pz > h - t * std::hypot(px, py) - 0.5 * d || pz < 0.5 * d) continue;
        out << id << ',' << px << ',' << py << ',' << pz << ',' << (id % 4) << ",2\n";
        ++id;
      }
  for (int i = 0; i < 20; ++i) out << id++ << ",0,0," << (h + 0.01 + i * 3e-4) << ",0,1\n";
}

}  // namespace sp::analysis::test
