#include "solver/insertion.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "solver/clump.h"

namespace sp {

std::int64_t insertionIntervalSteps(const Scene& scene, double stepS) {
  return std::max<std::int64_t>(1, std::llround(scene.fill.insertionIntervalS / stepS));
}

bool findInsertionRoom(const InsertionRegion& region, double bound, const std::vector<InsertionObstacle>& obstacles,
                       std::mt19937_64& rng, Vec3d& centre) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int attempt = 0; attempt < kInsertionTries; ++attempt) {
    const double rho = region.radiusM * std::sqrt(unit(rng));
    const double phi = 2 * std::numbers::pi * unit(rng);
    const double z = region.zLowM + (region.zHighM - region.zLowM) * unit(rng);
    const Vec3d c{region.centreXM + rho * std::cos(phi), region.centreYM + rho * std::sin(phi), z};
    bool room = true;
    for (const InsertionObstacle& p : obstacles) {
      const double dx = p.x - c.x, dy = p.y - c.y, dz = p.z - c.z;
      const double clear = (bound + p.w) * (1 + 1e-6);
      if (dx * dx + dy * dy + dz * dz < clear * clear) {
        room = false;
        break;
      }
    }
    if (room) {
      centre = c;
      return true;
    }
  }
  return false;
}

size_t insertDueGrains(const std::vector<GrainInit>& queue, size_t& next, double dueBy, const InsertionRegion& region,
                       std::vector<InsertionObstacle>& obstacles, std::mt19937_64& rng, std::int64_t& waits,
                       const std::function<void(const GrainInit&)>& append) {
  const size_t before = next;
  while (next < queue.size() && queue[next].dueTimeS <= dueBy) {
    GrainInit g = queue[next];
    if (!findInsertionRoom(region, boundingRadius(g.clump), obstacles, rng, g.positionM)) {
      ++waits;
      break;
    }
    append(g);
    ++next;
  }
  return next - before;
}

}  // namespace sp
