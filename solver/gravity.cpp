// Gravity that tilts with time (scene.gravity_tilt).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "solver/scene.h"

namespace sp {

double GravityTilt::angleDegAt(double timeS) const {
  if (!enabled() || !(timeS > startS)) return 0.0;
  return std::min(maxDeg, rateDegPerS * (timeS - startS));
}

Vec3d gravityAt(const Scene& scene, double timeS) {
  const Vec3d& g = scene.gravityMps2;
  if (!scene.gravityTilt.enabled()) return g;
  const double a = scene.gravityTilt.angleDegAt(timeS) * std::numbers::pi / 180.0;
  if (a == 0.0) return g;
  // A turn about y by -a: (0, 0, -g) goes to (g sin a, 0, -g cos a).
  const double c = std::cos(a), s = std::sin(a);
  return Vec3d(g.x * c - g.z * s, g.y, g.x * s + g.z * c);
}

}  // namespace sp
