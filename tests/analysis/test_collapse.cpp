#include <gtest/gtest.h>

#include <cmath>

#include "analysis/finite_size_scaling.h"
#include "synthetic.h"

using namespace sp::analysis;
using namespace sp::analysis::test;

namespace {
// P(E_k >= x | E_p) = G(x / E_p^D), G a truncated Pareto with a cut-off.
std::vector<CollapseCurve> curvesWithD(double D, unsigned seed) {
  std::vector<CollapseCurve> c;
  const double eps[] = {2e-3, 5e-3, 1.2e-2, 3e-2};
  for (int i = 0; i < 4; ++i) {
    auto y = truncatedParetoSamples(3000, 0.5, 1.0, 80.0, seed + static_cast<unsigned>(i));
    const double s = std::pow(eps[i], D);
    for (double& v : y) v *= 1e-6 * s;
    std::string label = "P";  // appended: GCC 12 warns falsely (-Wrestrict) on "P" + std::string
    label += std::to_string(i + 1);
    c.push_back({label, y, eps[i]});
  }
  return c;
}
}  // namespace

TEST(FiniteSizeScaling, RecoversKnownCollapseExponent) {
  for (double D : {0.56, 1.2}) {
    const auto c = curvesWithD(D, 10);
    CollapseOptions o;
    o.bootstrap = 100;
    const CollapseFit f = fitCollapse(c, o);
    std::printf("collapse D %.2f: D %.4f CI [%.4f, %.4f], spread %.3g (at 0: %.3g)\n", D, f.D, f.dCI.lo, f.dCI.hi,
                f.spreadAtD, f.spreadAtZero);
    EXPECT_NEAR(f.D, D, 0.05);
    EXPECT_LE(f.dCI.lo, D);
    EXPECT_GE(f.dCI.hi, D);
    EXPECT_LT(f.spreadAtD, 0.1 * f.spreadAtZero);
    EXPECT_LE(f.spreadAtD, collapseSpread(c, D + 0.1));
    EXPECT_LE(f.spreadAtD, collapseSpread(c, D - 0.1));
    EXPECT_EQ(f.curves, 4u);
  }
}

TEST(FiniteSizeScaling, NoScalingGivesDNearZero) {
  const auto c = curvesWithD(0.0, 20);
  const CollapseFit f = fitCollapse(c);
  EXPECT_NEAR(f.D, 0.0, 0.05);
}

TEST(FiniteSizeScaling, BadInput) {
  auto c = curvesWithD(0.5, 1);
  std::vector<CollapseCurve> one = {c[0]};
  EXPECT_THROW(fitCollapse(one), AnalysisError);
  auto same = c;
  for (auto& x : same) x.ep = 1.0;
  try {
    fitCollapse(same);
    FAIL();
  } catch (const AnalysisError& e) {
    EXPECT_NE(std::string(e.what()).find("same E_p"), std::string::npos) << e.what();
  }
  auto constant = c;
  constant[0].samples.assign(100, 1.0);
  constant[1].samples.assign(100, 1.0);
  constant[2].samples.assign(100, 1.0);
  EXPECT_THROW(fitCollapse(constant), AnalysisError);  // only one usable curve left
}
