#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "analysis/angle_of_repose.h"

using namespace sp::analysis;

namespace {
// Grains of diameter d on a jittered cubic lattice filling a cone of the given
// angle (apex at (x0, y0)), plus stray grains on the floor far away and some
// stream grains above the pile that must be ignored.
GrainPositions cone(double angleDeg, double radius, double x0, double y0, unsigned seed) {
  GrainPositions g;
  const double d = 250e-6, t = std::tan(angleDeg * std::numbers::pi / 180.0), h = radius * t;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jit(-0.25 * d, 0.25 * d);
  for (double z = 0.5 * d; z < h; z += d)
    for (double x = -radius; x <= radius; x += d)
      for (double y = -radius; y <= radius; y += d) {
        const double px = x + jit(rng), py = y + jit(rng), pz = z + jit(rng);
        const double r = std::hypot(px, py);
        if (pz > h - t * r - 0.5 * d || pz < 0.5 * d) continue;  // centres one radius below the surface
        g.x.push_back(px + x0);
        g.y.push_back(py + y0);
        g.z.push_back(pz);
        g.region.push_back(2);
      }
  std::uniform_real_distribution<double> far(1.3 * radius, 2.0 * radius);
  std::uniform_real_distribution<double> ang(0, 2 * std::numbers::pi);
  for (int i = 0; i < 15; ++i) {  // strays, 1.3-2 R out on the floor
    const double r = far(rng), a = ang(rng);
    g.x.push_back(x0 + r * std::cos(a));
    g.y.push_back(y0 + r * std::sin(a));
    g.z.push_back(0.5 * d);
    g.region.push_back(2);
  }
  for (int i = 0; i < 200; ++i) {  // the stream, high above the apex
    g.x.push_back(x0 + jit(rng));
    g.y.push_back(y0 + jit(rng));
    g.z.push_back(h + 0.01 + 1e-4 * i);
    g.region.push_back(1);
  }
  return g;
}
}  // namespace

TEST(AngleOfRepose, ConeOfKnownAngle) {
  for (double angle : {34.0, 25.0, 40.0}) {
    const GrainPositions g = cone(angle, 0.008, 3e-3, -2e-3, 5);
    const AngleOfRepose a = fitAngleOfRepose(g);
    std::printf("cone %.1f deg: fitted %.3f deg ± %.3f (sector SD %.3f), %zu grains, apex (%.2f, %.2f) mm\n", angle,
                a.angleDeg, a.stdErrDeg, a.sectorSpreadDeg, a.grains, a.apexX * 1e3, a.apexY * 1e3);
    EXPECT_NEAR(a.angleDeg, angle, 0.5);
    EXPECT_NEAR(a.apexX, 3e-3, 3e-4);
    EXPECT_NEAR(a.apexY, -2e-3, 3e-4);
    EXPECT_NEAR(a.radius, 0.008, 0.001);
    EXPECT_EQ(a.sectorAnglesDeg.size(), 8u);
    EXPECT_LT(a.sectorSpreadDeg, 2.0);
    EXPECT_FALSE(a.profileR.empty());
  }
}

TEST(AngleOfRepose, AllRegionsWhenAsked) {
  const GrainPositions g = cone(34.0, 0.006, 0, 0, 2);
  AngleOptions o;
  o.region = -1;  // the stream grains above the apex now count, the flank fit must still hold
  const AngleOfRepose a = fitAngleOfRepose(g, o);
  EXPECT_NEAR(a.angleDeg, 34.0, 1.0);
}

TEST(AngleOfRepose, TooFewGrains) {
  GrainPositions g;
  g.x = {0, 1e-3};
  g.y = {0, 0};
  g.z = {1e-3, 0};
  g.region = {2, 2};
  try {
    fitAngleOfRepose(g);
    FAIL();
  } catch (const AnalysisError& e) {
    EXPECT_NE(std::string(e.what()).find("only 2 pile grains"), std::string::npos) << e.what();
  }
}
